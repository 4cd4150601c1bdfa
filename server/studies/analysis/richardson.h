// Richardson extrapolation of a quantity computed at decreasing
// discretisation parameters h_1 > h_2 > ... (element length or time-step
// factor), assuming a(h) = L + c h^p. From the three finest levels the
// observed order p solves (a1 - a2) / (a2 - a3) = (h1^p - h2^p) / (h2^p - h3^p)
// (any ratios), then L = a3 - c h3^p. The study is declared NOT converging
// (and no estimate is given) when the successive differences change sign
// (non-monotone), do not shrink, or the observed order is outside
// [kMinOrder, kMaxOrder].
#ifndef LAMINATE_SERVER_STUDIES_ANALYSIS_RICHARDSON_H_
#define LAMINATE_SERVER_STUDIES_ANALYSIS_RICHARDSON_H_

#include <string>
#include <vector>

namespace laminate::studies {

inline constexpr double kMinOrder = 0.5;
inline constexpr double kMaxOrder = 5.0;

struct RichardsonResult {
  bool converges = false;
  double limit = 0;
  double order = 0;
  // |a_i - limit| per level (when it converges).
  std::vector<double> estimated_error;
  // Observed order of every consecutive triple (NaN where undefined).
  std::vector<double> triple_orders;
  std::string verdict;
};

// h strictly decreasing, positive; >= 3 levels.
RichardsonResult Richardson(const std::vector<double>& h, const std::vector<double>& a);

// The order of one triple, NaN when the differences change sign or vanish.
double ObservedOrder(double h1, double h2, double h3, double a1, double a2, double a3);

}  // namespace laminate::studies

#endif  // LAMINATE_SERVER_STUDIES_ANALYSIS_RICHARDSON_H_
