#include "server/studies/analysis/least_squares.h"

#include <algorithm>
#include <cmath>

#include "Eigen/Dense"

namespace laminate::studies {
namespace {

void Clamp(std::vector<double>* p, const std::vector<double>& lower,
           const std::vector<double>& upper) {
  for (size_t k = 0; k < p->size(); ++k) (*p)[k] = std::clamp((*p)[k], lower[k], upper[k]);
}

// Sum of squares, +inf when any residual is not finite (outside the model's
// domain: the step is then rejected like an uphill one).
double SumSquares(const ResidualFunction& f, const std::vector<double>& p, int n,
                  Eigen::VectorXd* r) {
  double s = 0;
  for (int i = 0; i < n; ++i) {
    const double v = f(p, i);
    (*r)(i) = v;
    if (!std::isfinite(v)) return INFINITY;
    s += v * v;
  }
  return s;
}

}  // namespace

LeastSquaresSummary SolveLeastSquares(const ResidualFunction& residual, int n,
                                      std::vector<double> start, const std::vector<double>& lower,
                                      const std::vector<double>& upper,
                                      const LeastSquaresOptions& options) {
  const int m = static_cast<int>(start.size());
  LeastSquaresSummary out;
  std::vector<double> p = std::move(start);
  Clamp(&p, lower, upper);
  Eigen::VectorXd r(n), r_try(n);
  double s = SumSquares(residual, p, n, &r);
  if (!std::isfinite(s)) {
    out.parameters = p;
    out.message = "the start point is outside the model's domain";
    return out;
  }
  double lambda = options.initial_lambda;
  Eigen::MatrixXd jac(n, m);
  int it = 0;
  for (; it < options.max_iterations; ++it) {
    // Forward-difference Jacobian, stepping inwards at an upper bound.
    for (int k = 0; k < m; ++k) {
      std::vector<double> q = p;
      double h = 1e-7 * std::max(std::abs(p[k]), 1e-3);
      if (q[k] + h > upper[k]) h = -h;
      q[k] += h;
      for (int i = 0; i < n; ++i) jac(i, k) = (residual(q, i) - r(i)) / h;
    }
    if (!jac.allFinite()) {
      out.message = "the Jacobian is not finite at the current point";
      break;
    }
    const Eigen::MatrixXd jtj = jac.transpose() * jac;
    const Eigen::VectorXd g = jac.transpose() * r;
    bool improved = false;
    for (int tries = 0; tries < 30 && !improved; ++tries) {
      Eigen::MatrixXd a = jtj;
      for (int k = 0; k < m; ++k) a(k, k) += lambda * std::max(jtj(k, k), 1e-30);
      const Eigen::VectorXd delta = a.ldlt().solve(-g);
      std::vector<double> q = p;
      for (int k = 0; k < m; ++k) q[k] += delta(k);
      Clamp(&q, lower, upper);
      const double s_try = SumSquares(residual, q, n, &r_try);
      if (s_try < s) {
        const double decrease = (s - s_try) / std::max(s, 1e-300);
        p = q;
        r = r_try;
        s = s_try;
        lambda = std::max(lambda / 3, 1e-12);
        improved = true;
        if (decrease < options.relative_tolerance) {
          out.converged = true;
        }
      } else {
        lambda *= 4;
      }
    }
    if (!improved) {
      // No downhill step at any damping: a (possibly bounded) minimum.
      out.converged = true;
      out.message = "no further decrease";
      break;
    }
    if (out.converged) {
      out.message = "relative decrease below tolerance";
      break;
    }
  }
  out.iterations = it + 1;
  if (!out.converged && out.message.empty()) out.message = "iteration limit reached";
  out.parameters = p;
  out.residuals.assign(r.data(), r.data() + n);
  out.sum_of_squares = s;
  return out;
}

}  // namespace laminate::studies
