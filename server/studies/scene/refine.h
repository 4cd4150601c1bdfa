// Scene transforms of the convergence study: refinement of the element
// length with the target dimensions and every ply's areal density kept (the
// ply fields are per area, so only element_length_m changes; the node count
// grows ~4x per halving), and the time-step factor at a fixed element length.
#ifndef LAMINATE_SERVER_STUDIES_SCENE_REFINE_H_
#define LAMINATE_SERVER_STUDIES_SCENE_REFINE_H_

#include "absl/status/statusor.h"
#include "laminate/v1/scene.pb.h"

namespace laminate::studies {

// Every ply at `element_length_m`; the step as `time_step_safety` x the
// stable limit (when > 0; an explicit time_step_s is cleared so the step
// follows the element length). InvalidArgument when the target sides are
// not whole multiples of the length.
absl::StatusOr<v1::Scene> WithElementLength(const v1::Scene& scene, double element_length_m,
                                            double time_step_safety);

// The step as `time_step_safety` x the stable limit (time_step_s cleared).
absl::StatusOr<v1::Scene> WithTimeStepFactor(const v1::Scene& scene, double time_step_safety);

}  // namespace laminate::studies

#endif  // LAMINATE_SERVER_STUDIES_SCENE_REFINE_H_
