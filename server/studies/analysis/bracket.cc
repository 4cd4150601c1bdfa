#include "server/studies/analysis/bracket.h"

#include <algorithm>
#include <cmath>

#include "absl/strings/str_format.h"

namespace laminate::studies {

BracketStep NextShots(const BracketOptions& options, const std::vector<Shot>& shots) {
  BracketStep step;
  bool tried_low = false, tried_high = false;
  double min_perf = INFINITY, max_tried = 0, min_tried = INFINITY;
  for (const Shot& s : shots) {
    tried_low |= s.velocity_m_s == options.low_m_s;
    tried_high |= s.velocity_m_s == options.high_m_s;
    max_tried = std::max(max_tried, s.velocity_m_s);
    min_tried = std::min(min_tried, s.velocity_m_s);
    if (s.perforated) min_perf = std::min(min_perf, s.velocity_m_s);
  }
  double max_stop_below = -INFINITY;
  bool any_stop = false;
  for (const Shot& s : shots) {
    if (s.perforated) continue;
    any_stop = true;
    if (s.velocity_m_s < min_perf) max_stop_below = std::max(max_stop_below, s.velocity_m_s);
    if (s.velocity_m_s > min_perf) ++step.inversions;
  }
  const int runs = static_cast<int>(shots.size());
  if (!tried_low || !tried_high) {
    if (!tried_low) step.next.push_back(options.low_m_s);
    if (!tried_high) step.next.push_back(options.high_m_s);
    step.message = "initial bracket";
    return step;
  }
  const bool have_bracket = std::isfinite(min_perf) && std::isfinite(max_stop_below);
  if (have_bracket) {
    step.have_bracket = true;
    step.low_m_s = max_stop_below;
    step.high_m_s = min_perf;
  }
  auto finish = [&](bool converged, std::string message) {
    step.next.clear();
    step.done = true;
    step.converged = converged;
    step.message = std::move(message);
    return step;
  };
  if (have_bracket && min_perf - max_stop_below <= options.tolerance_m_s) {
    return finish(true, absl::StrFormat("bracket [%.3f, %.3f] m/s within %.3g m/s after %d runs%s",
                                        max_stop_below, min_perf, options.tolerance_m_s, runs,
                                        step.inversions > 0
                                            ? absl::StrFormat("; %d stop(s) above the lowest "
                                                              "perforation (non-monotone)",
                                                              step.inversions)
                                            : ""));
  }
  if (runs >= options.max_runs) {
    return finish(false, absl::StrFormat("max_runs %d reached %s", options.max_runs,
                                         have_bracket ? absl::StrFormat("with bracket [%.3f, %.3f] m/s",
                                                                        max_stop_below, min_perf)
                                                      : std::string("without a bracket")));
  }
  if (!std::isfinite(min_perf)) {
    const double v = 2 * max_tried;
    if (v > kMaxBracketVelocity) {
      return finish(false, absl::StrFormat("no perforation up to %.1f m/s", max_tried));
    }
    step.next.push_back(v);
    step.message = "widening upwards";
    return step;
  }
  if (!any_stop || !std::isfinite(max_stop_below)) {
    const double v = 0.5 * min_tried;
    if (v < kMinBracketVelocity) {
      return finish(false, absl::StrFormat("perforated down to %.3g m/s", min_tried));
    }
    step.next.push_back(v);
    step.message = "widening downwards";
    return step;
  }
  const int k = std::max(1, std::min(options.probes, options.max_runs - runs));
  const double lo = max_stop_below, hi = min_perf;
  for (int i = 1; i <= k; ++i) step.next.push_back(lo + (hi - lo) * i / (k + 1));
  step.message = absl::StrFormat("bracket [%.3f, %.3f] m/s", lo, hi);
  return step;
}

}  // namespace laminate::studies
