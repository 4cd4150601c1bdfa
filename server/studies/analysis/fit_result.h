// The outcome of a curve fit, independent of the wire format.
#ifndef LAMINATE_SERVER_STUDIES_ANALYSIS_FIT_RESULT_H_
#define LAMINATE_SERVER_STUDIES_ANALYSIS_FIT_RESULT_H_

#include <string>
#include <vector>

namespace laminate::studies {

struct FitResult {
  std::vector<std::string> names;
  std::vector<double> parameters;
  // model - data at each point used, in the order given.
  std::vector<double> residuals;
  double rms_residual = 0;
  bool converged = false;
  int iterations = 0;
  std::string message;
};

}  // namespace laminate::studies

#endif  // LAMINATE_SERVER_STUDIES_ANALYSIS_FIT_RESULT_H_
