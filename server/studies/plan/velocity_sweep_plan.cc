// Velocity sweep: one member per impact velocity, all at once; the
// Lambert-Jonas fit and the SPEC eq. (12) energy-fraction fit on the
// perforating points.
#include <algorithm>
#include <cmath>

#include "absl/strings/str_format.h"
#include "server/studies/analysis/energy_fraction.h"
#include "server/studies/analysis/lambert_jonas.h"
#include "server/studies/plan/plan_util.h"
#include "server/studies/plan/study_plan.h"

namespace laminate::studies {

absl::StatusOr<PlanStep> PlanVelocitySweep(const v1::VelocitySweep& spec, const v1::Scene& scene,
                                           const Members& members, const std::string& prefix) {
  absl::StatusOr<std::vector<double>> velocities =
      ListOrRange(spec.velocities_m_s(), spec.range(), "velocity_sweep.velocities_m_s");
  if (!velocities.ok()) return velocities.status();
  std::sort(velocities->begin(), velocities->end());
  velocities->erase(std::unique(velocities->begin(), velocities->end()), velocities->end());
  for (double v : *velocities) {
    if (!(v > 0)) {
      return absl::InvalidArgumentError(
          absl::StrFormat("velocity_sweep.velocities_m_s: must be > 0, got %g", v));
    }
  }
  PlanStep step;
  bool all_done = true;
  int failed = 0;
  v1::VelocitySweepResult* r = step.result.mutable_velocity_sweep();
  std::vector<double> lj_v, lj_vr, e_imp, e_abs;
  double highest_stop = 0;
  const double mass = scene.projectile().mass_kg();
  for (double v : *velocities) {
    const std::string key = VelocityKey(prefix, v);
    step.wanted.push_back({key, AtVelocity(scene, v)});
    const v1::MemberRun* m = Find(members, key);
    if (m == nullptr || !Finished(*m)) {
      all_done = false;
      continue;
    }
    v1::SweepPoint* p = r->add_points();
    p->set_impact_velocity_m_s(v);
    p->set_job_id(m->job_id());
    p->set_outcome(m->outcome());
    if (!Succeeded(*m)) {
      ++failed;
      if (m->outcome() == v1::OUTCOME_UNSPECIFIED) p->set_outcome(v1::UNSTABLE);
      continue;
    }
    p->set_residual_velocity_m_s(m->residual_velocity_m_s());
    p->set_energy_absorbed_j(m->energy_absorbed_j());
    p->set_perforated(m->perforated());
    if (m->perforated() && m->residual_velocity_m_s() > 0) {
      lj_v.push_back(v);
      lj_vr.push_back(m->residual_velocity_m_s());
      e_imp.push_back(0.5 * mass * v * v);
      e_abs.push_back(m->energy_absorbed_j());
    } else if (!m->perforated()) {
      highest_stop = std::max(highest_stop, v);
    }
  }
  if (!all_done) return step;
  // A stop above a perforation is no lower bound of V_bl.
  if (!lj_v.empty() && highest_stop >= *std::min_element(lj_v.begin(), lj_v.end())) highest_stop = 0;
  ToProto(FitLambertJonas(lj_v, lj_vr, highest_stop), r->mutable_lambert_jonas());
  ToProto(FitEnergyFraction(e_imp, e_abs), r->mutable_energy_fraction());
  step.done = true;
  step.result.set_message(absl::StrFormat(
      "%d velocities, %d perforated, %d failed runs (left out of the fits)",
      static_cast<int>(velocities->size()), static_cast<int>(lj_v.size()), failed));
  return step;
}

}  // namespace laminate::studies
