// The sphere's search window (solver/sphere_contact.h) must follow nodes that
// are drawn in towards the axis from outside it: a node that ends up inside
// the sphere is pushed out wherever it started.
#include "solver/sphere_contact.h"

#include <algorithm>
#include <cmath>

#include "gtest/gtest.h"
#include "solver/builder.h"
#include "tests/solver/scenes.h"

namespace laminate::solver {
namespace {

// A 40 mm elastic sheet (1 mm elements) and the contact of a 9.5 mm sphere.
class SphereContactTest : public ::testing::Test {
 protected:
  void SetUp() override {
    auto built = internal::BuildModel(testing::ElasticSheet(0.040, 1e-3));
    ASSERT_TRUE(built.ok()) << built.status();
    model = std::move(*built);
    proj.radius_m = 4.75e-3;
    proj.mass_kg = 3.5e-3;
    contact.Init(model.plies, {0}, proj.radius_m);
  }
  internal::Model model;
  internal::ProjectileState proj;
  internal::SphereContact contact;
};

TEST_F(SphereContactTest, WindowGrowsToANodeDrawnInFromOutsideIt) {
  internal::PlyState& p = model.plies[0];
  proj.z_m = 0.0;  // the sphere's centre in the sheet's plane
  const int initial = contact.WindowNodes();

  // The node nearest (12 mm, 0) in the reference grid: well outside the
  // initial window (R/L + 2 = 7 nodes from the centre). Every other node is
  // put far behind the sphere, so that this node is the only one the push-out
  // can find.
  int far = -1;
  double best = 1e9;
  for (int n = 0; n < p.nodes(); ++n) {
    p.z[n] = -1.0;
    const double d = std::hypot(p.x0[n] - 12e-3, p.y0[n]);
    if (d < best) best = d, far = n;
  }
  ASSERT_GE(far, 0);
  ASSERT_EQ(far / p.nx, 0);  // on the row y = 0
  p.z[far] = 0.0;
  // The whole row is drawn in along x, the way a fabric is pulled towards the
  // axis: the window must widen as the row comes in, until the node is found.
  bool pushed = false;
  for (double s = 0.0; s <= 12e-3 && !pushed; s += 0.25e-3) {
    for (int i = 0; i < p.nx; ++i) p.x[i] = std::max(0.0, p.x0[i] - s);
    contact.BeforeStep(model.plies, proj, 1e-8, false);
    const auto r = contact.Apply(model.plies, proj, 1e-8);
    pushed = r.touching > 0;
  }
  ASSERT_TRUE(pushed) << "the node never was pushed out of the sphere";
  EXPECT_GT(contact.WindowNodes(), initial);
  EXPECT_NEAR(std::hypot(p.x[far], p.y[far], p.z[far]), proj.radius_m, 1e-12);
}

// The push-out's energy booking (CorrectionEnergy) needs each corrected
// node's velocity from before the step; the contact keeps it for its window
// nodes only (no per-node arrays), and must hand back exactly those values
// after the update has moved on.
TEST_F(SphereContactTest, KeepsTheWindowNodesVelocitiesFromBeforeTheStep) {
  internal::PlyState& p = model.plies[0];
  proj.z_m = -1.0;  // far away: nothing to push
  auto velocity = [](int n, int k, double t) { return 1e-3 * n + k + 10.0 * t; };
  for (int n = 0; n < p.nodes(); ++n)
    p.vx[n] = velocity(n, 0, 0), p.vy[n] = velocity(n, 1, 0), p.vz[n] = velocity(n, 2, 0);
  contact.BeforeStep(model.plies, proj, 1e-8, false);
  // The update changes every velocity after BeforeStep().
  for (int n = 0; n < p.nodes(); ++n)
    p.vx[n] = velocity(n, 0, 1), p.vy[n] = velocity(n, 1, 1), p.vz[n] = velocity(n, 2, 1);
  ASSERT_EQ(contact.windows().size(), 1u);
  const internal::SearchWindow& w = contact.windows()[0];
  int inside = 0;
  for (int j = 0; j < p.ny; ++j) {
    for (int i = 0; i < p.nx; ++i) {
      const int n = j * p.nx + i;
      double v[3];
      const bool in_window = i >= w.i0 && i <= w.i1 && j >= w.j0 && j <= w.j1;
      ASSERT_EQ(contact.PrevVelocity(0, n, v), in_window) << "node " << i << ", " << j;
      if (!in_window) continue;
      ++inside;
      EXPECT_EQ(v[0], velocity(n, 0, 0));
      EXPECT_EQ(v[1], velocity(n, 1, 0));
      EXPECT_EQ(v[2], velocity(n, 2, 0));
    }
  }
  EXPECT_GT(inside, 1);
  double v[3];
  EXPECT_FALSE(contact.PrevVelocity(1, w.j0 * p.nx + w.i0, v));  // no such ply kept
}

}  // namespace
}  // namespace laminate::solver
