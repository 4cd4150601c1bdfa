// The inter-ply contact (solver/ply_contact.h) books each push with the
// energy it really removes (CorrectionEnergy), which needs the pushed nodes'
// velocities from before the step. The contact keeps those for the nodes it
// may push, in BeforeStep(); a push must be booked with them, not with the
// velocities the update left (the ledger's tolerance would not see the
// difference: 0.04 J of 18 in the published run).
#include "solver/ply_contact.h"

#include <cmath>

#include "gtest/gtest.h"
#include "solver/builder.h"
#include "solver/sphere_contact.h"
#include "tests/solver/scenes.h"

namespace laminate::solver {
namespace {

TEST(PlyContactTest, BooksAPushWithTheVelocitiesFromBeforeTheStep) {
  Scene scene = testing::PublishedScene(100.0);
  scene.interfaces[0].kind = InterfaceKind::kContactOnly;  // every distal node loose
  auto model = internal::BuildModel(scene);
  ASSERT_TRUE(model.ok()) << model.status();
  auto& plies = model->plies;
  internal::PlyState& up = plies[0];
  internal::PlyState& lo = plies[1];
  internal::BondedInterface& bi = model->interfaces[0];
  ASSERT_FALSE(bi.debonded_nodes.empty());
  const double dt = 1e-8;
  // Distinct velocities before the step, and others after it (the update).
  auto before = [](int n, int k) { return 1e-3 * n + 0.5 * k; };
  auto after = [](int n, int k) { return -2e-3 * n + 3.0 * k + 7.0; };
  for (internal::PlyState* p : {&up, &lo})
    for (int n = 0; n < p->nodes(); ++n)
      p->vx[n] = before(n, 0), p->vy[n] = before(n, 1), p->vz[n] = before(n, 2);
  // Distal node O, away from every edge, moved 1 um through the upper ply
  // (to the impact side, -z) during the step: at the start of the step it
  // lay 1 um behind (positions then: u - v dt, with its velocity after).
  const int o = 20 * lo.nx + 20;
  lo.z[o] = -1e-6;
  internal::PlyContact contact;
  contact.BeforeStep(plies, bi);
  for (internal::PlyState* p : {&up, &lo})
    for (int n = 0; n < p->nodes(); ++n)
      p->vx[n] = after(n, 0), p->vy[n] = after(n, 1), p->vz[n] = after(n, 2);
  lo.vz[o] = -200.0;  // -2 um in the step
  lo.vx[o] = lo.vy[o] = 0.0;
  const internal::SphereContact sphere;  // no push-out, no window kept
  const auto r = contact.Apply(plies, bi, dt, sphere);

  // The pushes made: O back, its nearest upper node P (O's own index) forward.
  const auto& applied = contact.applied();
  ASSERT_EQ(applied.size(), 2u);
  double expected = 0.0, with_after = 0.0;
  for (const internal::VelocityCorrection& c : applied) {
    ASSERT_EQ(c.node, o);
    const internal::PlyState& p = plies[c.ply];
    // The velocity the push started from: after the update (O's own).
    const double vx = c.ply == 1 ? 0.0 : after(o, 0), vy = c.ply == 1 ? 0.0 : after(o, 1);
    const double vz = c.ply == 1 ? -200.0 : after(o, 2);
    expected -= internal::CorrectionEnergy(p.mass[o], vx, vy, vz, before(o, 0), before(o, 1),
                                           before(o, 2), c.dvx, c.dvy, c.dvz);
    with_after -=
        internal::CorrectionEnergy(p.mass[o], vx, vy, vz, vx, vy, vz, c.dvx, c.dvy, c.dvz);
  }
  EXPECT_NEAR(r.lost_j, expected, 1e-12 * std::abs(expected));
  // The check can tell the two apart.
  EXPECT_GT(std::abs(with_after - expected), 1e-6 * std::abs(expected));
}

}  // namespace
}  // namespace laminate::solver
