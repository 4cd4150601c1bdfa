// The element kernels (solver/fibre_elements.cc) on one row, called directly:
// the failure rule (SPEC §4) judges the law's stress, not the law's stress
// plus the artificial viscous stress (a numerical damping, not loading).
#include "solver/fibre_elements.h"

#include <vector>

#include "gtest/gtest.h"
#include "solver/model.h"

namespace laminate::solver::internal {
namespace {

// One row of n elastic elements, 1 mm long, between nodes (k mm, 0, 0) and
// the stretched ends (k mm + 1 mm (1 + eps), 0, 0): every element at strain eps.
struct Row {
  ElementSet set;
  std::vector<double> ax, ay, az, bx, by, bz;
  std::vector<double> fx, fy, fz;

  Row(int n, double eps, double eps_old, double viscosity_pa_s) {
    set.ni = n, set.nj = 1;
    set.rest_length_m = 1e-3;
    set.area_m2 = 1e-8;
    set.law = ElementLaw::kElastic;
    set.modulus_pa = 100e9;
    set.viscosity_pa_s = viscosity_pa_s;
    set.can_fail = true;
    set.strength_pa = 1e9;  // eps = 0.01
    set.factor.assign(n, 1.0);
    set.eps_old.assign(n, eps_old);
    RowTallies& r = set.rows;
    r.dissipated_j.assign(1, 0.0), r.artificial_j.assign(1, 0.0), r.released_j.assign(1, 0.0);
    r.released_new_j.assign(1, 0.0), r.failed_weight.assign(1, 0.0), r.stored_j.assign(1, 0.0);
    r.new_failures.assign(1, 0), r.intact.assign(1, kRowIntact);
    for (int k = 0; k < n; ++k) {
      ax.push_back(k * 1e-3), bx.push_back(k * 1e-3 + 1e-3 * (1.0 + eps));
      ay.push_back(0), az.push_back(0), by.push_back(0), bz.push_back(0);
    }
    fx.assign(n, 0.0), fy.assign(n, 0.0), fz.assign(n, 0.0);
  }
  void Step(double dt) {
    const ElementEnds ends{ax.data(), ay.data(), az.data(), bx.data(), by.data(), bz.data()};
    SelectElementRow(set, false)(set, 0, 0, set.ni, ends, dt, fx.data(), fy.data(), fz.data());
  }
};

// 7 elements: a 4-wide vector and a tail. The law's stress is 1 % over the
// strength; the elements shorten fast, so the viscous stress, negative,
// brings the total under it. They fail, as the law's stress says.
TEST(FibreElementsTest, FailureJudgesTheLawsStressNotTheViscousStress) {
  const double dt = 1e-8, eps = 0.0101;
  const double eps_old = eps + 1e-4;  // d eps/dt = -1e4 /s
  // q = viscosity x d eps/dt = 5e3 Pa s x -1e4 /s = -5e7 Pa: 1.01e9 -> 0.96e9.
  const double viscosity = 5e7 / 1e4;
  Row row(7, eps, eps_old, viscosity);
  row.Step(dt);
  EXPECT_EQ(row.set.rows.new_failures[0], 7);
  for (int k = 0; k < 7; ++k) EXPECT_EQ(row.set.factor[k], 0.0) << "element " << k;
  EXPECT_EQ(row.set.rows.intact[0], kRowWorn);
}

// The converse: a total stress over the strength made by the viscous stress
// alone (the elements lengthen fast, the law's stress is under the strength)
// breaks nothing.
TEST(FibreElementsTest, ViscousStressAloneBreaksNothing) {
  const double dt = 1e-8, eps = 0.0099;
  const double eps_old = eps - 1e-4;  // d eps/dt = +1e4 /s, q = +5e7 Pa
  Row row(7, eps, eps_old, 5e7 / 1e4);
  row.Step(dt);
  EXPECT_EQ(row.set.rows.new_failures[0], 0);
  for (int k = 0; k < 7; ++k) {
    EXPECT_EQ(row.set.factor[k], 1.0) << "element " << k;
    // Tension along +x on end b: the force on b points back, to -x; its size
    // is (sigma + q) A = (0.99e9 + 5e7) x 1e-8 N.
    EXPECT_NEAR(row.fx[k], -(0.99e9 + 5e7) * 1e-8, 1e-6) << "element " << k;
  }
}

}  // namespace
}  // namespace laminate::solver::internal
