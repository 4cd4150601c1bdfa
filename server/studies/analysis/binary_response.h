// Maximum-likelihood fit of a binary response (perforated or stopped) to
// impact velocity: P(perforate | v) = F((v - mu) / sigma) with F the normal
// CDF (probit) or the logistic function (logit, sigma is then its scale s).
// mu is V50. The confidence interval of mu is the profile likelihood-ratio
// interval: {mu : 2 (l_max - max_sigma l(mu, sigma)) <= chi2_1(level)}.
#ifndef LAMINATE_SERVER_STUDIES_ANALYSIS_BINARY_RESPONSE_H_
#define LAMINATE_SERVER_STUDIES_ANALYSIS_BINARY_RESPONSE_H_

#include <string>
#include <vector>

namespace laminate::studies {

enum class Link { kProbit, kLogit };

struct BinaryObservation {
  double velocity_m_s = 0;
  bool perforated = false;
};

struct BinaryResponseFit {
  // A finite maximum exists (the data overlap: some stop above some
  // perforation). When they are completely separated there is none: mu is
  // then the middle of the gap, sigma 0, and the interval is the gap.
  bool finite_mle = false;
  double mu = 0;
  double sigma = 0;
  double log_likelihood = 0;
  double ci_low = 0, ci_high = 0;
  double level = 0.95;
  int iterations = 0;
  std::string method;
  std::string message;
};

BinaryResponseFit FitBinaryResponse(const std::vector<BinaryObservation>& data, Link link,
                                    double level = 0.95);

// The standard normal quantile (for the chi-square bound and tests).
double NormalQuantile(double p);

}  // namespace laminate::studies

#endif  // LAMINATE_SERVER_STUDIES_ANALYSIS_BINARY_RESPONSE_H_
