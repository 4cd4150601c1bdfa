// One material point of the Zener solid (solver/zener.h) driven by a strain
// history, and the closed form for a quadratic history: shared by
// tests/solver/zener_test.cc and bench/zener_convergence.cc.
#ifndef LAMINATE_TESTS_SOLVER_ZENER_POINT_H_
#define LAMINATE_TESTS_SOLVER_ZENER_POINT_H_

#include <cmath>

#include "solver/zener.h"

namespace laminate::solver::testing {

// Drives the taut update eps2 <- a eps2 + b eps + d eps_old with the strain
// history eps(t) from rest up to n steps of dt; returns sigma = K1 (eps - eps2)
// at t = n dt.
template <typename StrainFn>
double IntegrateZenerPoint(const ZenerCoefficients& c, const ZenerParams& p, double dt, int n,
                           StrainFn eps_of_t) {
  double eps2 = 0.0, eps_old = eps_of_t(0.0);
  double eps = eps_old;
  for (int k = 1; k <= n; ++k) {
    eps = eps_of_t(k * dt);
    eps2 = c.a * eps2 + c.b * eps + c.d * eps_old;
    eps_old = eps;
  }
  return p.k1 * (eps - eps2);
}

// Closed form for eps = r t + q t^2 from rest (tau d eps2/dt = beta eps - eps2,
// eps2(0) = 0): eps2 = A t^2 + B t - tau B (1 - e^{-t/tau}), A = beta q,
// B = beta (r - 2 tau q). q = 0 must reduce to ZenerConstantRateStress.
inline double ZenerQuadraticStrainStress(const ZenerParams& p, double r, double q, double t) {
  const double tau = p.RelaxationTime();
  const double beta = p.k1 / (p.k1 + p.k2);
  const double a = beta * q, b = beta * (r - 2.0 * tau * q);
  const double eps2 = a * t * t + b * t - tau * b * (-std::expm1(-t / tau));
  return p.k1 * (r * t + q * t * t - eps2);
}

}  // namespace laminate::solver::testing

#endif  // LAMINATE_TESTS_SOLVER_ZENER_POINT_H_
