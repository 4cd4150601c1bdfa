// Parameter sweep: the Cartesian grid of the axes (each a numeric scene
// field by path, absolute or relative to the scene's value), and at every
// point either one plain run or the nested study, planned with the point's
// scene under the key prefix "p<i>/". A point whose nested study fails is
// reported as failed; the other points go on.
#include <cmath>

#include "absl/strings/str_format.h"
#include "server/studies/plan/plan_util.h"
#include "server/studies/plan/study_plan.h"
#include "server/studies/scene/field_path.h"

namespace laminate::studies {

absl::StatusOr<PlanStep> PlanParameterSweep(const v1::ParameterSweep& spec, const v1::Scene& scene,
                                            const Members& members, const std::string& prefix) {
  if (spec.axes().empty()) return absl::InvalidArgumentError("parameter_sweep.axes: at least one axis");
  if (spec.has_study() && (spec.study().has_scene() || !spec.study().scene_file().empty())) {
    return absl::InvalidArgumentError(
        "parameter_sweep.study.scene: must be empty (every point runs the sweep's scene with the "
        "point's values)");
  }
  std::vector<std::vector<double>> axis_values;
  std::vector<double> base;
  size_t points = 1;
  for (int a = 0; a < spec.axes_size(); ++a) {
    const v1::ParameterAxis& axis = spec.axes(a);
    const std::string field = absl::StrFormat("parameter_sweep.axes[%d]", a);
    absl::StatusOr<double> b = GetNumericField(scene, axis.path());
    if (!b.ok()) return absl::InvalidArgumentError(absl::StrCat(field, ".path: ", b.status().message()));
    base.push_back(*b);
    absl::StatusOr<std::vector<double>> v = ListOrRange(axis.values(), axis.range(), field + ".values");
    if (!v.ok()) return v.status();
    axis_values.push_back(*v);
    points *= v->size();
    if (points > 10000) return absl::InvalidArgumentError("parameter_sweep: at most 10000 grid points");
  }
  PlanStep step;
  v1::ParameterSweepResult* r = step.result.mutable_parameter_sweep();
  bool all_done = true;
  int failed_points = 0;
  for (size_t i = 0; i < points; ++i) {
    v1::ParameterPointResult* pr = r->add_points();
    v1::Scene point = scene;
    size_t rest = i;
    for (int a = spec.axes_size() - 1; a >= 0; --a) {
      const size_t n = axis_values[a].size();
      const size_t j = rest % n;
      rest /= n;
      const v1::ParameterAxis& axis = spec.axes(a);
      const double value = axis.relative() ? base[a] * axis_values[a][j] : axis_values[a][j];
      absl::Status s = SetNumericField(&point, axis.path(), value);
      if (!s.ok()) {
        return absl::InvalidArgumentError(
            absl::StrFormat("parameter_sweep.axes[%d].path: %s", a, s.message()));
      }
    }
    for (int a = 0; a < spec.axes_size(); ++a) {
      pr->add_paths(spec.axes(a).path());
      pr->add_values(*GetNumericField(point, spec.axes(a).path()));
    }
    const std::string point_prefix = absl::StrFormat("%sp%d/", prefix, static_cast<int>(i));
    if (!spec.has_study()) {
      const std::string key = point_prefix + "run";
      step.wanted.push_back({key, point});
      const v1::MemberRun* m = Find(members, key);
      if (m == nullptr || !Finished(*m)) {
        all_done = false;
        continue;
      }
      *pr->mutable_run() = *m;
      if (!Succeeded(*m)) ++failed_points;
      continue;
    }
    absl::StatusOr<PlanStep> inner = PlanStudy(spec.study(), point, members, point_prefix);
    if (!inner.ok()) {
      return absl::Status(inner.status().code(),
                          absl::StrCat("parameter_sweep.study: ", inner.status().message()));
    }
    for (MemberRequest& m : inner->wanted) step.wanted.push_back(std::move(m));
    *pr->mutable_result() = std::move(inner->result);
    if (inner->failed) {
      ++failed_points;
      pr->mutable_result()->set_message("failed: " + inner->error);
    } else if (!inner->done) {
      all_done = false;
    }
  }
  if (all_done) {
    step.done = true;
    step.result.set_message(
        absl::StrFormat("%d points, %d failed", static_cast<int>(points), failed_points));
  }
  return step;
}

}  // namespace laminate::studies
