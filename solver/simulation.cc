// Placeholder while the solver is written; replaced in the next commits.
#include "solver/simulation.h"

namespace laminate::solver {
const char* SolverVersion() { return "laminate-solver " LAMINATE_VERSION; }
absl::StatusOr<SceneEstimate> EstimateScene(const Scene&) {
  return absl::UnimplementedError("solver not built yet");
}
absl::StatusOr<std::unique_ptr<Simulation>> Simulation::Create(const Scene&, const SimulationOptions&) {
  return absl::UnimplementedError("solver not built yet");
}
}  // namespace laminate::solver
