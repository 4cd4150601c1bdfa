#include "solver/scene_estimate.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "solver/time_step.h"

namespace laminate::solver {

const char* SolverVersion() { return "laminate-solver " LAMINATE_VERSION; }

double DefaultEndTime(const Scene& scene) {
  const double half = 0.5 * std::min(scene.target.size_x_m, scene.target.size_y_m);
  return 2.0 * 2.0 * half / scene.projectile.velocity_m_s + 100e-6;
}

absl::StatusOr<SceneEstimate> EstimateScene(const Scene& scene) {
  auto step = ChooseTimeStep(scene);
  if (!step.ok()) return step.status();
  SceneEstimate e;
  const double l = scene.plies.empty() ? 1.0 : scene.plies[0].element_length_m;
  const int64_t ex = std::llround(scene.target.size_x_m / l);
  const int64_t ey = std::llround(scene.target.size_y_m / l);
  const bool sx = scene.symmetry != Symmetry::kFull, sy = scene.symmetry == Symmetry::kQuarter;
  const int64_t nx = sx ? ex / 2 + 1 : ex + 1, ny = sy ? ey / 2 + 1 : ey + 1;
  e.nodes = nx * ny * static_cast<int64_t>(scene.plies.size());
  e.elements = ((nx - 1) * ny + nx * (ny - 1)) * static_cast<int64_t>(scene.plies.size());
  e.stable_time_step_s = step->stable_s;
  e.time_step_s = step->chosen_s;
  e.end_time_s = scene.controls.end_time_s > 0 ? scene.controls.end_time_s : DefaultEndTime(scene);
  // In double first: an absurd end time (1e43 s) gives a count no int64_t
  // holds, and converting it would be undefined; it saturates instead (and
  // the caller's max_steps limit refuses it).
  const double steps = std::ceil(e.end_time_s / e.time_step_s - 1e-9);
  e.max_steps = steps < 9.0e18 ? static_cast<int64_t>(steps) : std::numeric_limits<int64_t>::max();
  return e;
}

}  // namespace laminate::solver
