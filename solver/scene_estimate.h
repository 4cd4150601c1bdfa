// What can be known about a scene without building it: the stable step, the
// node and step counts, the solver version. Its own small library
// (laminate_solver_scene) so that the server can validate and cache-key
// scenes without linking the solver.
#ifndef LAMINATE_SOLVER_SCENE_ESTIMATE_H_
#define LAMINATE_SOLVER_SCENE_ESTIMATE_H_

#include <cstdint>

#include "absl/status/statusor.h"
#include "solver/scene.h"

namespace laminate::solver {

// The solver's version, part of the cache key of every stored result.
const char* SolverVersion();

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

// The end time used when controls.end_time_s is 0: the projectile travelling
// twice the smaller half-span, plus the wave crossing time.
double DefaultEndTime(const Scene& scene);

}  // namespace laminate::solver

#endif  // LAMINATE_SOLVER_SCENE_ESTIMATE_H_
