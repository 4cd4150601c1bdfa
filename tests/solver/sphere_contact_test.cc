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

TEST(SphereContactTest, WindowGrowsToANodeDrawnInFromOutsideIt) {
  Scene scene = testing::ElasticSheet(0.040, 1e-3);
  auto model = internal::BuildModel(scene);
  ASSERT_TRUE(model.ok()) << model.status();
  internal::PlyState& p = model->plies[0];
  internal::ProjectileState proj;
  proj.radius_m = 4.75e-3;
  proj.mass_kg = 3.5e-3;
  proj.z_m = 0.0;  // the sphere's centre in the sheet's plane
  internal::SphereContact contact;
  contact.Init(model->plies, {0}, proj.radius_m);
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
    contact.BeforeStep(model->plies, proj, 1e-8, false);
    const auto r = contact.Apply(model->plies, proj, 1e-8);
    pushed = r.touching > 0;
  }
  ASSERT_TRUE(pushed) << "the node never was pushed out of the sphere";
  EXPECT_GT(contact.WindowNodes(), initial);
  EXPECT_NEAR(std::hypot(p.x[far], p.y[far], p.z[far]), proj.radius_m, 1e-12);
}

}  // namespace
}  // namespace laminate::solver
