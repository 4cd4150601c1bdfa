// Stability: every case of the matrix is one member (all at once); each row
// says what was expected, what happened (state, outcome, reason, energy
// residual, step) and whether they match. A SUCCEEDED run whose energy
// residual exceeds the scene's limit never counts as stable.
#include <cmath>

#include "absl/strings/str_format.h"
#include "proto_convert/scene_convert.h"
#include "server/studies/plan/plan_util.h"
#include "server/studies/plan/stability_matrix.h"
#include "server/studies/plan/study_plan.h"
#include "server/studies/scene/field_path.h"
#include "solver/scene_estimate.h"

namespace laminate::studies {
namespace {

absl::StatusOr<solver::SceneEstimate> Estimate(const v1::Scene& scene) {
  absl::StatusOr<solver::Scene> s = convert::SceneFromProto(scene);
  if (!s.ok()) return s.status();
  return solver::EstimateScene(*s);
}

// The case's scene. Only a bad case definition (a bad path) is an error
// here; a scene the server refuses is left to the submission (a refusal is
// a result of a stability study).
absl::StatusOr<v1::Scene> CaseScene(const v1::StabilityCase& c, const v1::Scene& scene,
                                    const std::string& field) {
  v1::Scene s = scene;
  for (int i = 0; i < c.settings_size(); ++i) {
    const v1::FieldSetting& f = c.settings(i);
    double value = f.value();
    if (f.relative()) {
      absl::StatusOr<double> base = GetNumericField(s, f.path());
      if (!base.ok()) {
        return absl::InvalidArgumentError(
            absl::StrFormat("%s.settings[%d].path: %s", field, i, base.status().message()));
      }
      value *= *base;
    }
    absl::Status st = SetNumericField(&s, f.path(), value);
    if (!st.ok()) {
      return absl::InvalidArgumentError(absl::StrFormat("%s.settings[%d].path: %s", field, i, st.message()));
    }
  }
  if (c.projectile_to_target_mass_ratio() > 0) {
    double areal = 0;
    for (const v1::Ply& p : s.plies()) areal += p.areal_density_kg_m2();
    const double target_mass = areal * s.target().size_x_m() * s.target().size_y_m();
    s.mutable_projectile()->set_mass_kg(c.projectile_to_target_mass_ratio() * target_mass);
  }
  if (c.relaxation_time_over_step() > 0 || c.step_factor_of_stable_limit() > 0) {
    absl::StatusOr<solver::SceneEstimate> e = Estimate(s);
    if (!e.ok()) {
      return absl::InvalidArgumentError(
          absl::StrFormat("%s: the stable step of the case's scene: %s", field, e.status().message()));
    }
    if (c.relaxation_time_over_step() > 0) {
      // Fix the step explicitly so that tau / dt is exactly as asked.
      const double dt = e->time_step_s;
      s.mutable_controls()->set_time_step_s(dt);
      for (v1::Material& m : *s.mutable_materials()) {
        if (m.law() == v1::ZENER) m.set_mu2_pa_s(c.relaxation_time_over_step() * dt * m.k2_pa());
      }
    }
    if (c.step_factor_of_stable_limit() > 0) {
      s.mutable_controls()->set_time_step_s(c.step_factor_of_stable_limit() * e->stable_time_step_s);
      s.mutable_controls()->set_allow_unstable_step(c.step_factor_of_stable_limit() > 1 &&
                                                    !c.refuse_unsafe_step());
    }
  }
  return s;
}

bool AsExpected(v1::StabilityExpectation e, const v1::StabilityRow& row, double limit) {
  const bool stable = !row.rejected() && row.state() == v1::Job::SUCCEEDED &&
                      row.outcome() != v1::UNSTABLE && std::isfinite(row.energy_residual()) &&
                      row.energy_residual() <= limit && std::isfinite(row.residual_velocity_m_s());
  const bool caught = !row.rejected() && row.state() == v1::Job::FAILED && row.outcome() == v1::UNSTABLE;
  switch (e) {
    case v1::EXPECT_STABLE: return stable;
    case v1::EXPECT_UNSTABLE: return caught;
    case v1::EXPECT_REJECTED: return row.rejected();
    case v1::EXPECT_STABLE_OR_CAUGHT: return stable || caught;
    default: return false;
  }
}

}  // namespace

absl::StatusOr<PlanStep> PlanStability(const v1::Stability& spec, const v1::Scene& scene,
                                       const Members& members, const std::string& prefix) {
  std::vector<v1::StabilityCase> cases(spec.cases().begin(), spec.cases().end());
  if (cases.empty()) cases = DefaultStabilityMatrix(scene);
  PlanStep step;
  v1::StabilityResult* r = step.result.mutable_stability();
  bool all_done = true;
  int good = 0, bad = 0;
  const double limit = scene.controls().max_energy_residual() > 0 ? scene.controls().max_energy_residual()
                                                                   : convert::scene_defaults::kMaxEnergyResidual;
  for (size_t i = 0; i < cases.size(); ++i) {
    const v1::StabilityCase& c = cases[i];
    if (c.name().empty() || c.name().find('/') != std::string::npos) {
      return absl::InvalidArgumentError(
          absl::StrFormat("stability.cases[%d].name: required, without '/'", static_cast<int>(i)));
    }
    v1::StabilityRow* row = r->add_rows();
    row->set_name(c.name());
    row->set_description(c.description());
    row->set_expected(c.expected());
    if (!c.not_applicable().empty()) {
      row->set_not_applicable(c.not_applicable());
      row->set_as_expected(true);
      continue;
    }
    absl::StatusOr<v1::Scene> s = CaseScene(c, scene, absl::StrFormat("stability.cases[%d]", static_cast<int>(i)));
    if (!s.ok()) return s.status();
    const std::string key = prefix + c.name();
    step.wanted.push_back({key, *std::move(s)});
    const v1::MemberRun* m = Find(members, key);
    if (m == nullptr || !Finished(*m)) {
      all_done = false;
      continue;
    }
    row->set_job_id(m->job_id());
    row->set_state(m->state());
    row->set_outcome(m->outcome());
    row->set_rejected(m->rejected());
    row->set_reason(!m->error().empty() ? m->error() : m->stop_reason());
    row->set_energy_residual(m->energy_residual());
    row->set_time_step_s(m->time_step_s());
    row->set_stable_time_step_s(m->stable_time_step_s());
    row->set_residual_velocity_m_s(m->residual_velocity_m_s());
    row->set_as_expected(AsExpected(c.expected(), *row, limit));
    (row->as_expected() ? good : bad) += 1;
  }
  r->set_as_expected(good);
  r->set_unexpected(bad);
  if (all_done) {
    step.done = true;
    step.result.set_message(absl::StrFormat("%d cases as expected, %d not", good, bad));
  }
  return step;
}

}  // namespace laminate::studies
