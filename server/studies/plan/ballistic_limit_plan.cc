// Ballistic limit: bracketing and k-section (analysis/bracket.h), replayed
// from the start over the finished members on every call, so the sequence
// of velocities is re-derived exactly after a restart. With a scatter
// ensemble, one such search per seed (in parallel), then a probit/logit
// maximum-likelihood fit to every shot of every seed for V50 and its
// profile-likelihood interval.
#include <algorithm>
#include <cmath>

#include "absl/strings/str_format.h"
#include "server/studies/analysis/binary_response.h"
#include "server/studies/analysis/bracket.h"
#include "server/studies/plan/plan_util.h"
#include "server/studies/plan/study_plan.h"

namespace laminate::studies {
namespace {

struct Search {
  BracketStep last;
  std::vector<Shot> shots;
  std::vector<MemberRequest> wanted;
  bool waiting = false;
  std::string failure;  // a member could not be used
};

Search RunSearch(const BracketOptions& options, const v1::Scene& scene, const Members& members,
                 const std::string& prefix) {
  Search s;
  for (int round = 0; round < 10000; ++round) {
    s.last = NextShots(options, s.shots);
    if (s.last.done) return s;
    std::vector<Shot> round_shots;
    for (double v : s.last.next) {
      const std::string key = VelocityKey(prefix, v);
      s.wanted.push_back({key, AtVelocity(scene, v)});
      const v1::MemberRun* m = Find(members, key);
      if (m == nullptr || !Finished(*m)) {
        s.waiting = true;
        continue;
      }
      if (!Succeeded(*m)) {
        s.failure = MemberProblem(*m);
        return s;
      }
      round_shots.push_back({v, m->perforated()});
    }
    if (s.waiting) return s;
    s.shots.insert(s.shots.end(), round_shots.begin(), round_shots.end());
  }
  s.failure = "bracket search did not end";
  return s;
}

}  // namespace

absl::StatusOr<PlanStep> PlanBallisticLimit(const v1::BallisticLimit& spec, const v1::Scene& scene,
                                            const Members& members, const std::string& prefix) {
  BracketOptions options;
  options.low_m_s = spec.low_m_s();
  options.high_m_s = spec.high_m_s();
  options.tolerance_m_s = spec.tolerance_m_s() > 0 ? spec.tolerance_m_s() : 1.0;
  options.max_runs = spec.max_runs() > 0 ? static_cast<int>(spec.max_runs()) : 40;
  options.probes = spec.probes_per_round() > 0 ? static_cast<int>(spec.probes_per_round()) : 1;
  if (!(options.low_m_s > 0) || !(options.high_m_s > options.low_m_s) ||
      !std::isfinite(options.high_m_s)) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "ballistic_limit: need 0 < low_m_s < high_m_s, got %g and %g", options.low_m_s,
        options.high_m_s));
  }
  if (options.probes > 64) {
    return absl::InvalidArgumentError("ballistic_limit.probes_per_round: at most 64");
  }
  if (options.max_runs > 1000) return absl::InvalidArgumentError("ballistic_limit.max_runs: at most 1000");
  PlanStep step;
  v1::BallisticLimitResult* r = step.result.mutable_ballistic_limit();

  if (!spec.has_ensemble()) {
    Search s = RunSearch(options, scene, members, prefix);
    step.wanted = std::move(s.wanted);
    r->set_runs_used(static_cast<int>(s.shots.size()));
    r->set_low_m_s(s.last.low_m_s);
    r->set_high_m_s(s.last.high_m_s);
    if (!s.failure.empty()) {
      step.failed = true;
      step.error = s.failure;
      return step;
    }
    if (s.waiting) return step;
    step.done = true;
    r->set_converged(s.last.converged);
    r->set_limit_m_s(s.last.have_bracket ? 0.5 * (s.last.low_m_s + s.last.high_m_s) : 0);
    r->set_message(s.last.message);
    step.result.set_message(s.last.message);
    return step;
  }

  const v1::ScatterEnsemble& e = spec.ensemble();
  if (e.seeds() < 2 || e.seeds() > 1000) {
    return absl::InvalidArgumentError(
        absl::StrFormat("ballistic_limit.ensemble.seeds: must be in [2, 1000], got %d", e.seeds()));
  }
  if (!(e.weibull_modulus() > 0)) {
    return absl::InvalidArgumentError("ballistic_limit.ensemble.weibull_modulus: must be > 0");
  }
  const double level = e.confidence() > 0 ? e.confidence() : 0.95;
  if (!(level > 0 && level < 1)) {
    return absl::InvalidArgumentError("ballistic_limit.ensemble.confidence: must be in (0, 1)");
  }
  std::vector<int> mats(e.materials().begin(), e.materials().end());
  if (mats.empty()) {
    for (int i = 0; i < scene.materials_size(); ++i) {
      if (scene.materials(i).strength_pa() > 0) mats.push_back(i);
    }
  }
  if (mats.empty()) {
    return absl::InvalidArgumentError(
        "ballistic_limit.ensemble: no material has a strength (strength_pa > 0) to scatter");
  }
  for (int i : mats) {
    if (i < 0 || i >= scene.materials_size()) {
      return absl::InvalidArgumentError(absl::StrFormat(
          "ballistic_limit.ensemble.materials: index %d out of range (%d materials)", i,
          scene.materials_size()));
    }
  }
  BracketOptions seed_options = options;
  if (e.seed_tolerance_m_s() > 0) seed_options.tolerance_m_s = e.seed_tolerance_m_s();
  std::vector<BinaryObservation> data;
  bool waiting = false;
  int runs = 0;
  for (uint32_t k = 0; k < e.seeds(); ++k) {
    const uint64_t seed = e.first_seed() + k;
    v1::Scene s_scene = scene;
    for (int i : mats) {
      s_scene.mutable_materials(i)->set_strength_weibull_modulus(e.weibull_modulus());
      s_scene.mutable_materials(i)->set_strength_seed(seed);
    }
    Search s = RunSearch(seed_options, s_scene, members, absl::StrFormat("%ss%d/", prefix, seed));
    for (MemberRequest& m : s.wanted) step.wanted.push_back(std::move(m));
    if (!s.failure.empty()) {
      step.failed = true;
      step.error = s.failure;
      return step;
    }
    waiting |= s.waiting;
    runs += static_cast<int>(s.shots.size());
    v1::BallisticLimitResult::SeedLimit* sl = r->add_seeds();
    sl->set_seed(seed);
    sl->set_low_m_s(s.last.low_m_s);
    sl->set_high_m_s(s.last.high_m_s);
    sl->set_runs(static_cast<int>(s.shots.size()));
    sl->set_converged(!s.waiting && s.last.converged);
    for (const Shot& shot : s.shots) data.push_back({shot.velocity_m_s, shot.perforated});
  }
  r->set_runs_used(runs);
  if (waiting) return step;
  const Link link = e.link() == v1::LOGIT ? Link::kLogit : Link::kProbit;
  BinaryResponseFit fit = FitBinaryResponse(data, link, level);
  r->set_link(link == Link::kLogit ? v1::LOGIT : v1::PROBIT);
  r->set_v50_m_s(fit.mu);
  r->set_spread_m_s(fit.sigma);
  r->mutable_v50_interval()->set_low(fit.ci_low);
  r->mutable_v50_interval()->set_high(fit.ci_high);
  r->mutable_v50_interval()->set_level(level);
  r->mutable_v50_interval()->set_method(fit.method);
  r->set_fit_message(fit.message);
  // The overall bracket: highest stop below the lowest perforation over all seeds.
  double min_perf = INFINITY, max_stop = -INFINITY;
  for (const BinaryObservation& o : data) {
    if (o.perforated) min_perf = std::min(min_perf, o.velocity_m_s);
  }
  for (const BinaryObservation& o : data) {
    if (!o.perforated && o.velocity_m_s < min_perf) max_stop = std::max(max_stop, o.velocity_m_s);
  }
  if (std::isfinite(min_perf) && std::isfinite(max_stop)) {
    r->set_low_m_s(max_stop);
    r->set_high_m_s(min_perf);
    r->set_limit_m_s(0.5 * (max_stop + min_perf));
  }
  bool all_converged = true;
  for (const auto& sl : r->seeds()) all_converged &= sl.converged();
  r->set_converged(all_converged && fit.finite_mle);
  step.done = true;
  step.result.set_message(absl::StrFormat(
      "V50 %.2f m/s, %.0f%% interval [%.2f, %.2f] m/s (%s), spread %.2f m/s, %d runs over %d seeds",
      fit.mu, 100 * level, fit.ci_low, fit.ci_high, fit.method, fit.sigma, runs, e.seeds()));
  r->set_message(step.result.message());
  return step;
}

}  // namespace laminate::studies
