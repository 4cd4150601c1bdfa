#include "server/studies/scene/refine.h"

#include <cmath>

#include "absl/strings/str_format.h"

namespace laminate::studies {
namespace {

absl::Status WholeMultiple(const char* name, double size, double length) {
  const double n = size / length;
  if (std::abs(n - std::round(n)) > 1e-6 * std::max(1.0, n)) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "element length %.6g m: target.%s = %.6g m is not a whole multiple (%.6g elements)", length,
        name, size, n));
  }
  return absl::OkStatus();
}

}  // namespace

absl::StatusOr<v1::Scene> WithElementLength(const v1::Scene& scene, double element_length_m,
                                            double time_step_safety) {
  if (!(element_length_m > 0) || !std::isfinite(element_length_m)) {
    return absl::InvalidArgumentError(
        absl::StrFormat("element length: must be > 0, got %.6g", element_length_m));
  }
  absl::Status s = WholeMultiple("size_x_m", scene.target().size_x_m(), element_length_m);
  if (s.ok()) s = WholeMultiple("size_y_m", scene.target().size_y_m(), element_length_m);
  if (!s.ok()) return s;
  v1::Scene out = scene;
  for (v1::Ply& p : *out.mutable_plies()) p.set_element_length_m(element_length_m);
  if (time_step_safety > 0) {
    out.mutable_controls()->set_time_step_safety(time_step_safety);
    out.mutable_controls()->clear_time_step_s();
  }
  return out;
}

absl::StatusOr<v1::Scene> WithTimeStepFactor(const v1::Scene& scene, double time_step_safety) {
  if (!(time_step_safety > 0 && time_step_safety <= 1)) {
    return absl::InvalidArgumentError(
        absl::StrFormat("time-step factor: must be in (0, 1], got %.6g", time_step_safety));
  }
  v1::Scene out = scene;
  out.mutable_controls()->set_time_step_safety(time_step_safety);
  out.mutable_controls()->clear_time_step_s();
  return out;
}

}  // namespace laminate::studies
