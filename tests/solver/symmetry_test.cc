// Symmetry (SPEC §1): a normal impact at the centre run as a QUARTER, HALF
// and FULL model of the published scene at 300 m/s must agree to round-off
// in the integrated quantities: the projectile velocity on every series row
// up to the first fibre failure (relative 1e-9), and the residual velocity
// (0.5 %). Cost: quarter + half + full = 7 quarter runs of 100 us, ~6 s
// (at the 0.5 x limit step).
#include <algorithm>
#include <cmath>
#include <cstdio>

#include "gtest/gtest.h"
#include "tests/solver/scenes.h"

namespace laminate::solver {
namespace {

using testing::Column;
using testing::PublishedScene;
using testing::RunScene;

TEST(SymmetryTest, QuarterHalfFullAgree) {
  const double v = 300.0;
  const Symmetry kinds[3] = {Symmetry::kQuarter, Symmetry::kHalf, Symmetry::kFull};
  const char* names[3] = {"quarter", "half", "full"};
  RunResult r[3];
  for (int k = 0; k < 3; ++k) {
    Scene s = PublishedScene(v, kinds[k]);
    // Perforation begins ~10-20 us after impact; by 100 us the sphere is
    // through and the residual velocity has settled to within a few m/s.
    s.controls.end_time_s = 100e-6;
    r[k] = RunScene(s);
    const Summary& m = r[k].summary;
    std::printf("[symmetry] %-7s: %s (%s) nodes %lld, first failure %.6g s, residual %.6g m/s, "
                "failed %.6g, delaminated %.6g m2, wall %.2f s\n",
                names[k], OutcomeName(m.outcome), m.stop_reason.c_str(),
                static_cast<long long>(m.nodes), m.first_failure_time_s, m.residual_velocity_m_s,
                m.failed_elements, m.delaminated_area_m2, m.wall_time_s);
  }
  EXPECT_EQ(r[1].summary.nodes, 2 * (56 * 121));
  EXPECT_EQ(r[2].summary.nodes, 2 * (111 * 121));
  double t_fail = 1e300;
  for (const auto& x : r) {
    ASSERT_GT(x.summary.first_failure_time_s, 0.0) << "no fibre failed at 300 m/s";
    t_fail = std::min(t_fail, x.summary.first_failure_time_s);
  }
  for (int k = 1; k < 3; ++k) {
    EXPECT_EQ(r[k].summary.first_failure_time_s, r[0].summary.first_failure_time_s) << names[k];
    EXPECT_EQ(r[k].summary.time_step_s, r[0].summary.time_step_s);
  }
  const std::vector<double> t0 = Column(r[0].series, "time_s");
  const std::vector<double> v0 = Column(r[0].series, "projectile_velocity_m_s");
  double worst_before = 0;
  int compared = 0;
  for (int k = 1; k < 3; ++k) {
    const std::vector<double> tk = Column(r[k].series, "time_s");
    const std::vector<double> vk = Column(r[k].series, "projectile_velocity_m_s");
    const size_t n = std::min(t0.size(), tk.size());
    for (size_t i = 0; i < n && t0[i] < t_fail; ++i) {
      ASSERT_EQ(tk[i], t0[i]) << names[k] << " row " << i << ": sample times differ";
      const double rel = std::abs(vk[i] - v0[i]) / std::abs(v0[i]);
      worst_before = std::max(worst_before, rel);
      EXPECT_LE(rel, 1e-9) << names[k] << " row " << i << " t " << t0[i];
      ++compared;
    }
  }
  double vmin = 1e300, vmax = -1e300;
  for (const auto& x : r) {
    vmin = std::min(vmin, x.summary.residual_velocity_m_s);
    vmax = std::max(vmax, x.summary.residual_velocity_m_s);
  }
  const double spread = (vmax - vmin) / vmax;
  std::printf("[symmetry] %d rows before the first failure (%.4g s): max relative velocity "
              "difference %.3g; residual velocity spread %.4g %% (%.6g .. %.6g m/s)\n",
              compared, t_fail, worst_before, 100 * spread, vmin, vmax);
  ::testing::Test::RecordProperty("velocity_difference_before_failure", std::to_string(worst_before));
  ::testing::Test::RecordProperty("residual_velocity_spread", std::to_string(spread));
  EXPECT_GT(compared, 10);
  for (int k = 1; k < 3; ++k) EXPECT_EQ(r[k].summary.outcome, r[0].summary.outcome) << names[k];
  EXPECT_LE(spread, 0.005);
  // KNOWN FAILURE today: the models part company within the first microsecond
  // (4.7e-4 relative in velocity before the first failure at 300 m/s, 1.5 %
  // in residual velocity at 100 us); FullModelMirrorTest below shows the full model is not mirror
  // symmetric itself once bonds break (inter-ply contact).
  // The impact actually slowed the sphere (a meaningful residual).
  EXPECT_LT(vmax, v);
}


// Max |uz(x, y) - uz(-x, y)| and |uz(x, y) - uz(x, -y)| over a FULL-model
// snapshot ply, relative to max |uz|.
void MirrorDifference(const PlySnapshot& p, double* dx, double* dy) {
  double mx = 0, my = 0, um = 0;
  for (int j = 0; j < p.ny; ++j)
    for (int i = 0; i < p.nx; ++i) {
      const int n = j * p.nx + i;
      mx = std::max(mx, std::abs(p.uz_m[n] - p.uz_m[j * p.nx + (p.nx - 1 - i)]));
      my = std::max(my, std::abs(p.uz_m[n] - p.uz_m[(p.ny - 1 - j) * p.nx + i]));
      um = std::max(um, std::abs(p.uz_m[n]));
    }
  *dx = mx / um, *dy = my / um;
}

// The FULL model must itself be mirror symmetric about x = 0 and y = 0 (the
// scene is). Localises the disagreement above. Cost ~0.6 s per case (5 us).
//  - one ply, or two plies with unbreakable bonds: symmetric to 1e-14;
//  - KNOWN FAILURE: the published two plies, whose bonds break at once
//    (delta_debond = 1.1 um at this step) and hand the pairs to the inter-ply
//    contact (solver/ply_contact.cc): asymmetric from the first microsecond.
//    Suspects: the first face with alpha, beta >= 0 wins ("break"), so a
//    node O lying on a grid line through P (alpha or beta = 0: every node of
//    the axes) gets the normal of whichever face comes first in the fixed
//    order +x, +y, -x, -y; and the nearest-node walk breaks distance ties by
//    the same order. Mirror images of a node pick non-mirrored faces.
struct MirrorCase {
  const char* name;
  bool single_ply, unbreakable, contact_only;
};

void PrintTo(const MirrorCase& c, std::ostream* os) { *os << c.name; }

class FullModelMirrorTest : public ::testing::TestWithParam<MirrorCase> {};

TEST_P(FullModelMirrorTest, DeflectionFieldIsMirrorSymmetric) {
  const MirrorCase c = GetParam();
  Scene s = PublishedScene(300.0, Symmetry::kFull);
  if (c.single_ply) s.plies.resize(1), s.interfaces.clear();
  if (c.unbreakable) s.interfaces[0].bond_strength_pa = 1e15;
  if (c.contact_only) s.interfaces[0].kind = InterfaceKind::kContactOnly;
  s.controls.end_time_s = 5e-6;
  s.controls.snapshot_times_s = {1e-6, 5e-6};
  const RunResult r = RunScene(s);
  ASSERT_EQ(r.snapshots.size(), 2u);
  for (const Snapshot& snap : r.snapshots) {
    for (size_t k = 0; k < snap.plies.size(); ++k) {
      double dx, dy;
      MirrorDifference(snap.plies[k], &dx, &dy);
      std::printf("[symmetry] full model, %s, t %.3g us, ply %zu: mirror differences x %.3g, y %.3g "
                  "(of max uz); delaminated %.4g m2\n",
                  c.name, snap.time_s * 1e6, k, dx, dy, r.summary.delaminated_area_m2);
      EXPECT_LT(dx, 1e-10) << c.name << ": uz(x,y) != uz(-x,y) at t " << snap.time_s << " ply " << k;
      EXPECT_LT(dy, 1e-10) << c.name << ": uz(x,y) != uz(x,-y) at t " << snap.time_s << " ply " << k;
    }
  }
}

INSTANTIATE_TEST_SUITE_P(
    Cases, FullModelMirrorTest,
    ::testing::Values(MirrorCase{"single_ply", true, false, false},
                      MirrorCase{"unbreakable_bonds", false, true, false},
                      MirrorCase{"published", false, false, false},
                      MirrorCase{"contact_only", false, false, true}),
    [](const ::testing::TestParamInfo<MirrorCase>& i) { return std::string(i.param.name); });

}  // namespace
}  // namespace laminate::solver
