// Helpers shared by the study kinds.
#ifndef LAMINATE_SERVER_STUDIES_PLAN_PLAN_UTIL_H_
#define LAMINATE_SERVER_STUDIES_PLAN_PLAN_UTIL_H_

#include <string>

#include "absl/strings/str_format.h"
#include "laminate/v1/study.pb.h"
#include "server/studies/analysis/fit_result.h"
#include "server/studies/plan/study_plan.h"

namespace laminate::studies {

inline std::string VelocityKey(const std::string& prefix, double v) {
  return absl::StrFormat("%sv%011.5f", prefix, v);
}

inline v1::Scene AtVelocity(const v1::Scene& scene, double v) {
  v1::Scene s = scene;
  s.mutable_projectile()->set_velocity_m_s(v);
  return s;
}

inline const v1::MemberRun* Find(const Members& members, const std::string& key) {
  auto it = members.find(key);
  return it == members.end() ? nullptr : &it->second;
}

// Why a finished member is not usable, in words.
inline std::string MemberProblem(const v1::MemberRun& m) {
  if (m.rejected()) return absl::StrFormat("member %s refused: %s", m.key(), m.error());
  return absl::StrFormat("member %s (job %s) ended %s%s%s", m.key(), m.job_id(),
                         v1::Job::State_Name(m.state()), m.error().empty() ? "" : ": ", m.error());
}

inline void ToProto(const FitResult& f, v1::Fit* out) {
  for (const std::string& n : f.names) out->add_parameter_names(n);
  for (double p : f.parameters) out->add_parameters(p);
  for (double r : f.residuals) out->add_residuals(r);
  out->set_rms_residual(f.rms_residual);
  out->set_converged(f.converged);
  out->set_iterations(f.iterations);
  out->set_message(f.message);
}

}  // namespace laminate::studies

#endif  // LAMINATE_SERVER_STUDIES_PLAN_PLAN_UTIL_H_
