// Bracketing and k-section of a ballistic limit, as a pure function of the
// shots already finished: given the (velocity, perforated) pairs, what to
// shoot next. Restart-safe by construction (the state is the shots).
//   1. Shoot the initial guesses low and high.
//   2. No stop yet: shoot half the lowest velocity tried; no perforation
//      yet: twice the highest (until kMaxVelocity).
//   3. Bracket [lo, hi]: hi = lowest perforating velocity, lo = highest
//      stopping velocity below it. Done when hi - lo <= tolerance; else
//      shoot `probes` velocities evenly inside (1 = bisection).
#ifndef LAMINATE_SERVER_STUDIES_ANALYSIS_BRACKET_H_
#define LAMINATE_SERVER_STUDIES_ANALYSIS_BRACKET_H_

#include <string>
#include <vector>

namespace laminate::studies {

inline constexpr double kMaxBracketVelocity = 20000;  // m/s
inline constexpr double kMinBracketVelocity = 0.01;   // m/s

struct Shot {
  double velocity_m_s = 0;
  bool perforated = false;
};

struct BracketOptions {
  double low_m_s = 0;
  double high_m_s = 0;
  double tolerance_m_s = 1;
  int max_runs = 40;
  int probes = 1;
};

struct BracketStep {
  // Velocities to shoot next (empty when done or failed).
  std::vector<double> next;
  bool done = false;
  bool converged = false;  // done with a bracket within tolerance
  bool have_bracket = false;
  double low_m_s = 0, high_m_s = 0;
  // Stops above the lowest perforation (noise / non-monotone response).
  int inversions = 0;
  std::string message;
};

BracketStep NextShots(const BracketOptions& options, const std::vector<Shot>& shots);

}  // namespace laminate::studies

#endif  // LAMINATE_SERVER_STUDIES_ANALYSIS_BRACKET_H_
