// Smith's closed form for a transverse impact at constant velocity V on a
// single elastic yarn (modulus E, density rho, c = sqrt(E/rho)), shared by the
// Smith tests, the Zener yarn test and bench/zener_convergence (which prints
// the exact values of examples/studies/zener_yarn_*.json). See smith_test.cc
// for the derivation of the two speeds.
#ifndef LAMINATE_TESTS_SOLVER_SMITH_CLOSED_FORM_H_
#define LAMINATE_TESTS_SOLVER_SMITH_CLOSED_FORM_H_

#include <cmath>

namespace laminate::solver::testing {

// V / c for the strain eps behind the longitudinal front.
inline double SmithVelocity(double eps) {
  return std::sqrt(2.0 * eps * std::sqrt(eps * (1.0 + eps)) - eps * eps);
}

// eps for V / c, by bisection (V/c increases with eps on [0, 1]).
inline double SmithStrain(double v_over_c) {
  double lo = 0.0, hi = 1.0;
  for (int k = 0; k < 200; ++k) {
    const double mid = 0.5 * (lo + hi);
    (SmithVelocity(mid) < v_over_c ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

// Work done by the sphere by time t on a yarn of linear density
// `kg_per_m` struck at V (both arms): 2 T sin(theta) V t, with T = E A eps,
// A = kg_per_m / rho, the kink speed in material coordinates
// U_L = c sqrt(eps / (1 + eps)) and sin(theta) = V / ((1 + eps) U_L).
inline double SmithEnergyPutIn(double e_pa, double rho, double kg_per_m, double v, double t) {
  const double c = std::sqrt(e_pa / rho);
  const double eps = SmithStrain(v / c);
  const double tension = e_pa * (kg_per_m / rho) * eps;
  const double u_l = c * std::sqrt(eps / (1.0 + eps));
  const double sin_theta = v / ((1.0 + eps) * u_l);
  return 2.0 * tension * sin_theta * v * t;
}

}  // namespace laminate::solver::testing

#endif  // LAMINATE_TESTS_SOLVER_SMITH_CLOSED_FORM_H_
