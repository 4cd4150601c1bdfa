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
#include "solver/scene_estimate.h"

namespace laminate::solver {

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
  // Flush subnormal numbers to zero on every thread of the run (MXCSR FTZ and
  // DAZ on x86; solver/flush_denormals.h). Off only to measure what it saves.
  bool flush_denormals = true;
  // Merge bonded pairs inside the ply update (solver/bonds.h): two bonded
  // plies move each bonded pair as one node of the summed mass, a stack of
  // three or more merges row by row. Off: one merge pass after the sphere
  // push-out, the published order of operations (the same bits as the row
  // merge, the same motion to rounding as the pair update); kept to test
  // both and to measure what they save.
  bool merge_bonds_in_update = true;
  // Rows of elements whose area factors are all 1 (but perhaps the first, 0.5
  // on the symmetry line x = 0) run a kernel that reads no factor
  // (solver/fibre_elements.cc); a row leaves it at its first failure. The
  // same bits either way; off to test that and to measure what it saves.
  bool intact_row_kernels = true;
  // Force buffers of rows up to kFixedForceStride - 1 nodes use that constant
  // stride (solver/ply_update.h), wider rows nx + 1; off: nx + 1 for every
  // row. The same bits either way; off to test the wide rows' path on any
  // grid and to measure what the constant saves.
  bool fixed_force_stride = true;
};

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
