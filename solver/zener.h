// The fibre's three-element (Zener) solid, SPEC §4, eq. (9)-(10).
//
// State variable: the strain eps2 of the Kelvin-Voigt unit (K2 parallel to
// mu2). The stress is sigma = K1 (eps - eps2). Backward Euler on
//   mu2 d(eps2)/dt = sigma - K2 eps2
// gives
//   eps2_t = (mu2 eps2_{t-dt} + K1 dt eps_t) / ((K1 + K2) dt + mu2)
// and substituting sigma_{t-dt} = K1 (eps_{t-dt} - eps2_{t-dt}) shows that
// sigma_t = K1 (eps_t - eps2_t) is exactly the published update eq. (10):
//   sigma_t = [mu2 sigma_{t-dt} + K1 K2 eps_t dt + K1 mu2 (eps_t - eps_{t-dt})]
//             / [(K1 + K2) dt + mu2].
// One state variable per element instead of two (sigma, eps), and the slack
// (tension-only) state needs no special memory: see ZenerCoefficients.
//
// Tension only: a fibre buckles rather than carry compression. When
// eps < eps2 the fibre is slack: sigma = 0, so spring K1 is unloaded and the
// Kelvin-Voigt unit relaxes on its own, mu2 d(eps2)/dt = -K2 eps2. It becomes
// taut again when eps exceeds the (slowly creeping) eps2.
#ifndef LAMINATE_SOLVER_ZENER_H_
#define LAMINATE_SOLVER_ZENER_H_

#include <cmath>

namespace laminate::solver {

struct ZenerParams {
  double k1 = 0, k2 = 0, mu2 = 0;
  double RelaxationTime() const { return mu2 / (k1 + k2); }
  double RelaxedModulus() const { return k1 * k2 / (k1 + k2); }
};

// eps2_new = a * eps2_old + b * eps + d * eps_old   (taut)
// eps2_new = c * eps2_old                           (slack)
struct ZenerCoefficients {
  double a = 0, b = 0, c = 0, d = 0;

  // Backward Euler: the published eq. (10), first order in dt (d = 0: the
  // previous strain is not needed).
  static ZenerCoefficients BackwardEuler(const ZenerParams& p, double dt) {
    const double den = (p.k1 + p.k2) * dt + p.mu2;
    return {p.mu2 / den, p.k1 * dt / den, p.mu2 / (p.mu2 + p.k2 * dt), 0.0};
  }

  // Exponential integrator: the exact solution of the taut ODE
  //   tau d(eps2)/dt = beta eps(t) - eps2,  beta = K1/(K1+K2), tau = mu2/(K1+K2)
  // for a strain linear within the step (eps_old -> eps). Second order in dt
  // for smooth strain histories, unconditionally stable, exact in the stiff
  // limit. Needs the previous strain: one more value per element.
  static ZenerCoefficients Exponential(const ZenerParams& p, double dt) {
    const double tau = p.mu2 / (p.k1 + p.k2);
    const double beta = p.k1 / (p.k1 + p.k2);
    const double x = dt / tau;
    const double e = std::exp(-x);
    // g = (1 - e^-x)/x, by series for tiny x to keep its precision.
    const double g = x < 1e-5 ? 1.0 - 0.5 * x + x * x / 6.0 : -std::expm1(-x) / x;
    return {e, beta * (1.0 - g), std::exp(-dt * p.k2 / p.mu2), beta * (g - e)};
  }
};

// Stress at constant strain rate r from rest, the closed form of eq. (9):
//   sigma(t) = K2 r t K1/(K1+K2) + K1^2 mu2 r/(K1+K2)^2 (1 - exp(-t/tau)).
inline double ZenerConstantRateStress(const ZenerParams& p, double rate, double t) {
  const double s = p.k1 + p.k2;
  const double tau = p.mu2 / s;
  return p.k2 * rate * t * p.k1 / s + p.k1 * p.k1 * p.mu2 * rate / (s * s) * (1.0 - std::exp(-t / tau));
}

// Stored energy density of the solid: 1/2 K1 (eps-eps2)^2 (taut) + 1/2 K2 eps2^2.
inline double ZenerEnergyDensity(const ZenerParams& p, double eps, double eps2) {
  const double e1 = eps > eps2 ? eps - eps2 : 0.0;
  return 0.5 * p.k1 * e1 * e1 + 0.5 * p.k2 * eps2 * eps2;
}

}  // namespace laminate::solver

#endif  // LAMINATE_SOLVER_ZENER_H_
