// The solver's public entry point:
//   auto sim = Simulation::Create(scene, options);   // validated scene in
//   RunResult r = (*sim)->Run(&observer);             // summary says why it stopped
#ifndef LAMINATE_SOLVER_SIMULATION_H_
#define LAMINATE_SOLVER_SIMULATION_H_

#include <functional>
#include <memory>

#include "absl/status/statusor.h"
#include "solver/observer.h"
#include "solver/run_result.h"
#include "solver/scene.h"

namespace laminate::solver {

// The solver's version, part of the cache key of every stored result.
const char* SolverVersion();

struct SimulationOptions {
  // Worker threads for the node/element stages. Results are bit-identical
  // for any value.
  int threads = 1;
  // Host-set initial conditions for verification runs (not part of a scene):
  // a velocity field on the plies' nodes, called with the node's reference
  // position and ply index.
  std::function<void(int ply, double x_m, double y_m, double* vx, double* vy, double* vz)>
      initial_velocity;
  // Leave the projectile out altogether (free vibration of the target).
  bool without_projectile = false;
};

// Derived numbers of a scene, for validation and for users (docs, limits).
struct SceneEstimate {
  int64_t nodes = 0;
  int64_t elements = 0;
  double stable_time_step_s = 0;
  double time_step_s = 0;
  double end_time_s = 0;
  int64_t max_steps = 0;
};

// Cheap: no allocation of the node arrays. Fails with InvalidArgument for a
// time step above the stable limit (unless allowed).
absl::StatusOr<SceneEstimate> EstimateScene(const Scene& scene);

class Simulation {
 public:
  static absl::StatusOr<std::unique_ptr<Simulation>> Create(
      const Scene& scene, const SimulationOptions& options = {});
  virtual ~Simulation() = default;
  // Runs to a stop rule. `observer` may be null.
  virtual RunResult Run(Observer* observer) = 0;
};

}  // namespace laminate::solver

#endif  // LAMINATE_SOLVER_SIMULATION_H_
