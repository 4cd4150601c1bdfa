// Convergence ("error against run time"): the scene at each element length
// (fixed step factor) or each step factor (fixed element length), never
// both at once, so the two errors are not confused. All levels run in
// parallel; Richardson extrapolation (analysis/richardson.h) over them, or a
// plain "does not converge" verdict with the numbers.
#include <algorithm>
#include <cmath>
#include <functional>

#include "absl/strings/str_format.h"
#include "server/studies/analysis/richardson.h"
#include "server/studies/plan/plan_util.h"
#include "server/studies/plan/study_plan.h"
#include "server/studies/scene/field_path.h"
#include "server/studies/scene/refine.h"

namespace laminate::studies {
namespace {

// The quantity of interest of a finished, succeeded member; NaN with a
// reason when it has none.
double Quantity(v1::QuantityOfInterest q, const v1::MemberRun& m, std::string* why) {
  switch (q) {
    case v1::QUANTITY_OF_INTEREST_UNSPECIFIED:
    case v1::RESIDUAL_VELOCITY:
      return m.residual_velocity_m_s();
    case v1::ENERGY_ABSORBED:
      return m.energy_absorbed_j();
    case v1::FIRST_FAILURE_TIME:
      if (m.first_failure_time_s() < 0) {
        *why = "no fibre failed";
        return NAN;
      }
      return m.first_failure_time_s();
    case v1::MAX_DEFLECTION:
      return m.max_deflection_m();
    case v1::SERIES_NORM:
      if (!m.has_series_norm() || !std::isfinite(m.series_norm())) {
        *why = "no series norm (is the column in the time series?)";
        return NAN;
      }
      return m.series_norm();
    default:
      *why = "unknown quantity";
      return NAN;
  }
}

}  // namespace

absl::StatusOr<PlanStep> PlanConvergence(const v1::Convergence& spec, const v1::Scene& scene,
                                         const Members& members, const std::string& prefix) {
  std::vector<double> levels;
  std::vector<double> given;
  const bool by_length = spec.refine() == v1::ELEMENT_LENGTH;
  if (by_length) {
    levels.assign(spec.element_lengths_m().begin(), spec.element_lengths_m().end());
  } else if (spec.refine() == v1::TIME_STEP) {
    levels.assign(spec.time_step_factors().begin(), spec.time_step_factors().end());
  } else {
    return absl::InvalidArgumentError("convergence.refine: ELEMENT_LENGTH or TIME_STEP");
  }
  const char* field = by_length ? "convergence.element_lengths_m" : "convergence.time_step_factors";
  if (levels.size() < 3) {
    return absl::InvalidArgumentError(absl::StrFormat("%s: at least 3 levels (%d given)", field,
                                                      static_cast<int>(levels.size())));
  }
  given = levels;
  for (int a = 0; a < spec.per_level_size(); ++a) {
    if (spec.per_level(a).values_size() != static_cast<int>(levels.size())) {
      return absl::InvalidArgumentError(absl::StrFormat(
          "convergence.per_level[%d].values: one value per level (%d levels, %d values)", a,
          static_cast<int>(levels.size()), spec.per_level(a).values_size()));
    }
  }
  std::sort(levels.begin(), levels.end(), std::greater<double>());
  for (size_t i = 0; i + 1 < levels.size(); ++i) {
    if (!(levels[i] > levels[i + 1]) || !(levels[i + 1] > 0)) {
      return absl::InvalidArgumentError(absl::StrFormat("%s: levels must be distinct and > 0", field));
    }
  }
  if (spec.quantity() == v1::SERIES_NORM && spec.series_column().empty()) {
    return absl::InvalidArgumentError("convergence.series_column: required for SERIES_NORM");
  }
  if (spec.time_step_safety() < 0 || spec.time_step_safety() > 1) {
    return absl::InvalidArgumentError("convergence.time_step_safety: must be in [0, 1]");
  }
  PlanStep step;
  v1::ConvergenceResult* r = step.result.mutable_convergence();
  r->set_quantity(spec.quantity() == v1::QUANTITY_OF_INTEREST_UNSPECIFIED ? v1::RESIDUAL_VELOCITY
                                                                          : spec.quantity());
  r->set_refine(spec.refine());
  if (spec.has_exact_value()) r->set_exact_value(spec.exact_value());
  bool all_done = true;
  std::vector<double> h, a;
  std::string level_problem;
  for (size_t i = 0; i < levels.size(); ++i) {
    // The per-level settings follow the level as given (before sorting),
    // and come first: they may change what the refinement checks.
    v1::Scene level_scene = scene;
    const size_t k = std::find(given.begin(), given.end(), levels[i]) - given.begin();
    for (int a = 0; a < spec.per_level_size(); ++a) {
      const v1::ParameterAxis& axis = spec.per_level(a);
      double value = axis.values(static_cast<int>(k));
      if (axis.relative()) {
        absl::StatusOr<double> base = GetNumericField(level_scene, axis.path());
        if (!base.ok()) {
          return absl::InvalidArgumentError(
              absl::StrFormat("convergence.per_level[%d].path: %s", a, base.status().message()));
        }
        value *= *base;
      }
      absl::Status set = SetNumericField(&level_scene, axis.path(), value);
      if (!set.ok()) {
        return absl::InvalidArgumentError(
            absl::StrFormat("convergence.per_level[%d].path: %s", a, set.message()));
      }
    }
    absl::StatusOr<v1::Scene> s = by_length
                                      ? WithElementLength(level_scene, levels[i], spec.time_step_safety())
                                      : WithTimeStepFactor(level_scene, levels[i]);
    if (!s.ok()) {
      return absl::InvalidArgumentError(absl::StrFormat("%s[%d]: %s", field, static_cast<int>(i),
                                                        s.status().message()));
    }
    const std::string key = absl::StrFormat("%sL%d", prefix, static_cast<int>(i));
    v1::ConvergenceLevel* lv = r->add_levels();
    lv->set_parameter(levels[i]);
    lv->set_element_length_m(s->plies(0).element_length_m());
    lv->set_time_step_safety(s->controls().time_step_safety());
    step.wanted.push_back({key, *std::move(s)});
    const v1::MemberRun* m = Find(members, key);
    if (m == nullptr || !Finished(*m)) {
      all_done = false;
      continue;
    }
    lv->set_job_id(m->job_id());
    lv->set_outcome(m->outcome());
    lv->set_wall_time_s(m->wall_time_s());
    lv->set_nodes(m->nodes());
    lv->set_steps(m->steps());
    lv->set_time_step_s(m->time_step_s());
    if (!Succeeded(*m)) {
      if (level_problem.empty()) level_problem = MemberProblem(*m);
      continue;
    }
    std::string why;
    const double q = Quantity(r->quantity(), *m, &why);
    if (!std::isfinite(q)) {
      if (level_problem.empty()) level_problem = absl::StrFormat("level %d: %s", static_cast<int>(i), why);
      continue;
    }
    lv->set_quantity(q);
    if (spec.has_exact_value()) {
      lv->set_true_error(std::abs(q - spec.exact_value()));
      lv->set_has_true_error(true);
    }
    h.push_back(levels[i]);
    a.push_back(q);
  }
  if (!all_done) return step;
  step.done = true;
  if (!level_problem.empty()) {
    r->set_converges(false);
    r->set_verdict("does not converge: a level has no value (" + level_problem + ")");
    step.result.set_message(r->verdict());
    return step;
  }
  RichardsonResult rich = Richardson(h, a);
  r->set_converges(rich.converges);
  r->set_verdict(rich.verdict);
  for (double p : rich.triple_orders) r->add_triple_orders(p);
  if (rich.converges) {
    r->set_richardson_estimate(rich.limit);
    r->set_observed_order(rich.order);
    for (int i = 0; i < r->levels_size(); ++i) {
      r->mutable_levels(i)->set_estimated_error(rich.estimated_error[i]);
      r->mutable_levels(i)->set_has_estimated_error(true);
    }
  } else {
    r->set_observed_order(rich.order);
  }
  step.result.set_message(rich.verdict);
  return step;
}

}  // namespace laminate::studies
