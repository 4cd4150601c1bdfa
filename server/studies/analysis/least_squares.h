// Small dense nonlinear least squares: Levenberg-Marquardt with a
// forward-difference Jacobian and box bounds (parameters are clamped into
// [lower, upper] after every step). For fits of a handful of parameters to a
// few dozen points; no allocation concerns.
#ifndef LAMINATE_SERVER_STUDIES_ANALYSIS_LEAST_SQUARES_H_
#define LAMINATE_SERVER_STUDIES_ANALYSIS_LEAST_SQUARES_H_

#include <functional>
#include <string>
#include <vector>

namespace laminate::studies {

struct LeastSquaresOptions {
  int max_iterations = 200;
  // Stop when the relative decrease of the sum of squares is below this.
  double relative_tolerance = 1e-12;
  double initial_lambda = 1e-3;
};

struct LeastSquaresSummary {
  std::vector<double> parameters;
  std::vector<double> residuals;  // model - data, at the solution
  double sum_of_squares = 0;
  int iterations = 0;
  bool converged = false;
  std::string message;
};

// residual(params, i) = model_i(params) - data_i for i in [0, n).
using ResidualFunction = std::function<double(const std::vector<double>& params, int i)>;

LeastSquaresSummary SolveLeastSquares(const ResidualFunction& residual, int n,
                                      std::vector<double> start, const std::vector<double>& lower,
                                      const std::vector<double>& upper,
                                      const LeastSquaresOptions& options = {});

}  // namespace laminate::studies

#endif  // LAMINATE_SERVER_STUDIES_ANALYSIS_LEAST_SQUARES_H_
