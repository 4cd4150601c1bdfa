#include "server/studies/analysis/lambert_jonas.h"

#include <algorithm>
#include <cmath>

#include "server/studies/analysis/least_squares.h"

namespace laminate::studies {

double LambertJonas(double a, double p, double v_bl, double v_i) {
  if (v_i <= v_bl) return 0.0;
  return a * std::pow(std::pow(v_i, p) - std::pow(v_bl, p), 1.0 / p);
}

FitResult FitLambertJonas(const std::vector<double>& v_i, const std::vector<double>& v_r,
                          double highest_stop_m_s) {
  FitResult out;
  out.names = {"a", "p", "v_bl_m_s"};
  const int n = static_cast<int>(v_i.size());
  if (n < 3 || v_r.size() != v_i.size()) {
    out.message = "needs at least 3 perforating points (" + std::to_string(n) + " given)";
    return out;
  }
  const double v_min = *std::min_element(v_i.begin(), v_i.end());
  const double lo_bl = std::clamp(highest_stop_m_s, 0.0, v_min);
  const double hi_bl = v_min * (1 - 1e-9);
  auto residual = [&](const std::vector<double>& q, int i) {
    return LambertJonas(q[0], q[1], q[2], v_i[i]) - v_r[i];
  };
  LeastSquaresSummary best;
  best.sum_of_squares = INFINITY;
  for (double p0 : {1.5, 2.0, 3.0, 5.0}) {
    for (double f : {0.1, 0.5, 0.9}) {
      const double bl0 = lo_bl + f * (hi_bl - lo_bl);
      LeastSquaresSummary s =
          SolveLeastSquares(residual, n, {0.9, p0, bl0}, {1e-6, 1.0, lo_bl}, {1.5, 10.0, hi_bl});
      if (s.sum_of_squares < best.sum_of_squares) best = s;
    }
  }
  out.parameters = best.parameters;
  out.residuals = best.residuals;
  out.rms_residual = std::sqrt(best.sum_of_squares / n);
  out.converged = best.converged && std::isfinite(best.sum_of_squares);
  out.iterations = best.iterations;
  out.message = "Levenberg-Marquardt, best of 12 starts: " + best.message;
  if (n == 3) out.message += " (3 points, 3 parameters: an exact fit, no residual check)";
  return out;
}

}  // namespace laminate::studies
