#include "server/studies/analysis/energy_fraction.h"

#include <cmath>
#include <string>

namespace laminate::studies {

FitResult FitEnergyFraction(const std::vector<double>& impact_energy_j,
                            const std::vector<double>& absorbed_energy_j) {
  FitResult out;
  out.names = {"k", "c"};
  const size_t n = impact_energy_j.size();
  if (n != absorbed_energy_j.size() || n < 2) {
    out.message = "needs at least 2 points (" + std::to_string(n) + " given)";
    return out;
  }
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  for (size_t i = 0; i < n; ++i) {
    const double e = impact_energy_j[i], frac = absorbed_energy_j[i] / e;
    if (!(e > 0) || !(frac > 0) || frac > 1 + 1e-12) {
      out.message = "point " + std::to_string(i) + ": energy fraction " + std::to_string(frac) +
                    " outside (0, 1] (impact " + std::to_string(e) + " J)";
      return out;
    }
    const double x = std::log(e), y = std::log(frac);
    sx += x, sy += y, sxx += x * x, sxy += x * y;
  }
  const double dn = static_cast<double>(n);
  const double det = dn * sxx - sx * sx;
  if (!(std::abs(det) > 1e-12 * dn * sxx)) {
    out.message = "all impact energies are equal: the exponent is undetermined";
    return out;
  }
  const double c = (dn * sxy - sx * sy) / det;
  const double ln_k = (sy - c * sx) / dn;
  const double k = std::exp(ln_k);
  double ss = 0;
  for (size_t i = 0; i < n; ++i) {
    const double e = impact_energy_j[i];
    const double r = k * std::pow(e, c) - absorbed_energy_j[i] / e;
    out.residuals.push_back(r);
    ss += r * r;
  }
  out.parameters = {k, c};
  out.rms_residual = std::sqrt(ss / dn);
  out.converged = true;
  out.iterations = 1;
  out.message = "linear least squares in log-log coordinates";
  return out;
}

}  // namespace laminate::studies
