#include "solver/bonds.h"

#include <algorithm>

#include "solver/select_bits.h"

namespace laminate::solver::internal {

bool BondStage::Breaks(const PlyState& a, const PlyState& b, const BondedInterface& bi,
                       int n) const {
  const double dx = b.x[n] - a.x[n], dy = b.y[n] - a.y[n], dz = b.z[n] - a.z[n];
  // delta is the same for every node: a node on a symmetry plane has half the
  // bond area and half the mass.
  const double delta = bi.delta_debond_m;
  const bool opening = dz > 0.0;
  return (opening || both_directions_) && dx * dx + dy * dy + dz * dz > delta * delta;
}

void BondStage::Rows(std::vector<PlyState>& plies, BondedInterface& bi, int j0, int j1) {
  PlyState& a = plies[bi.upper];
  PlyState& b = plies[bi.upper + 1];
  const int nx = a.nx;
  const double d2max = bi.delta_debond_m * bi.delta_debond_m;
  const bool both = both_directions_;
  double* __restrict ax = a.x.data();
  double* __restrict ay = a.y.data();
  double* __restrict az = a.z.data();
  double* __restrict avx = a.vx.data();
  double* __restrict avy = a.vy.data();
  double* __restrict avz = a.vz.data();
  double* __restrict bx = b.x.data();
  double* __restrict by = b.y.data();
  double* __restrict bz = b.z.data();
  double* __restrict bvx = b.vx.data();
  double* __restrict bvy = b.vy.data();
  double* __restrict bvz = b.vz.data();
  const double* __restrict wa = bi.merge_wa.data();
  const double* __restrict wb = bi.merge_wb.data();
  double* __restrict bonded = bi.bonded.data();
  for (int j = j0; j < j1; ++j) {
    int broke = 0;
    // Branch-free so that it vectorises: every pair is merged or kept by a
    // select; a breaking bond (rare) is flagged for the serial scan.
#pragma GCC ivdep
    for (int n = j * nx; n < (j + 1) * nx; ++n) {
      const double dx = bx[n] - ax[n], dy = by[n] - ay[n], dz = bz[n] - az[n];
      const bool is_bonded = bonded[n] != 0.0;
      const bool breaks = is_bonded && (dz > 0.0 || both) && dx * dx + dy * dy + dz * dz > d2max;
      const bool merge = is_bonded && !breaks;
      broke |= static_cast<int>(breaks);
      bonded[n] = merge ? 1.0 : 0.0;
      const double ca = wa[n], cb = wb[n];
      const double x = ca * ax[n] + cb * bx[n];
      const double y = ca * ay[n] + cb * by[n];
      const double z = ca * az[n] + cb * bz[n];
      const double vx = ca * avx[n] + cb * bvx[n];
      const double vy = ca * avy[n] + cb * bvy[n];
      const double vz = ca * avz[n] + cb * bvz[n];
      ax[n] = SelectBits(merge, x, ax[n]), bx[n] = SelectBits(merge, x, bx[n]);
      ay[n] = SelectBits(merge, y, ay[n]), by[n] = SelectBits(merge, y, by[n]);
      az[n] = SelectBits(merge, z, az[n]), bz[n] = SelectBits(merge, z, bz[n]);
      avx[n] = SelectBits(merge, vx, avx[n]), bvx[n] = SelectBits(merge, vx, bvx[n]);
      avy[n] = SelectBits(merge, vy, avy[n]), bvy[n] = SelectBits(merge, vy, bvy[n]);
      avz[n] = SelectBits(merge, vz, avz[n]), bvz[n] = SelectBits(merge, vz, bvz[n]);
    }
    bi.row_new_debond[j] = broke != 0;
  }
}

double BondStage::CorrectionLoss(
    const std::vector<PlyState>& plies, const BondedInterface& bi,
    const std::vector<const std::vector<VelocityCorrection>*>& corrections) {
  // Gather the corrections of each bonded pair's two nodes.
  touched_.clear();
  const int n_nodes = plies[bi.upper].nodes();
  if (ca_.size() < 3 * static_cast<size_t>(n_nodes)) {
    ca_.assign(3 * n_nodes, 0.0);
    cb_.assign(3 * n_nodes, 0.0);
  }
  for (const auto* list : corrections) {
    for (const VelocityCorrection& c : *list) {
      if (c.ply != bi.upper && c.ply != bi.upper + 1) continue;
      if (bi.bonded[c.node] == 0.0) continue;
      std::vector<double>& dst = c.ply == bi.upper ? ca_ : cb_;
      dst[3 * c.node] += c.dvx, dst[3 * c.node + 1] += c.dvy, dst[3 * c.node + 2] += c.dvz;
      touched_.push_back(c.node);
    }
  }
  std::sort(touched_.begin(), touched_.end());
  touched_.erase(std::unique(touched_.begin(), touched_.end()), touched_.end());
  const PlyState& a = plies[bi.upper];
  const PlyState& b = plies[bi.upper + 1];
  double lost = 0.0;
  for (int n : touched_) {
    double* pa = &ca_[3 * n];
    double* pb = &cb_[3 * n];
    if (!Breaks(a, b, bi, n)) {
      const double mu = a.mass[n] * b.mass[n] / (a.mass[n] + b.mass[n]);
      const double rx = a.vx[n] - b.vx[n], ry = a.vy[n] - b.vy[n], rz = a.vz[n] - b.vz[n];
      lost += 0.5 * mu * (rx * (pa[0] - pb[0]) + ry * (pa[1] - pb[1]) + rz * (pa[2] - pb[2]));
    }
    pa[0] = pa[1] = pa[2] = pb[0] = pb[1] = pb[2] = 0.0;
  }
  return lost;
}

BondStepResult BondStage::Apply(
    ThreadPool& pool, std::vector<PlyState>& plies, BondedInterface& bi,
    const std::vector<const std::vector<VelocityCorrection>*>& corrections) {
  bi.merge_lost_j += CorrectionLoss(plies, bi, corrections);
  const size_t pairs = static_cast<size_t>(plies[bi.upper].nodes());
  if (bi.merge_wa.size() != pairs) {
    // The same two divisions the merge did per step: the same bits.
    const auto& ma = plies[bi.upper].mass;
    const auto& mb = plies[bi.upper + 1].mass;
    bi.merge_wa.resize(pairs);
    bi.merge_wb.resize(pairs);
    for (size_t n = 0; n < pairs; ++n) {
      const double w = ma[n] + mb[n];
      bi.merge_wa[n] = ma[n] / w;
      bi.merge_wb[n] = mb[n] / w;
    }
  }
  const int ny = plies[bi.upper].ny;
  const int tasks = (ny + rows_per_task_ - 1) / rows_per_task_;
  pool.ParallelFor(tasks, [&](int t) {
    Rows(plies, bi, t * rows_per_task_, std::min(ny, (t + 1) * rows_per_task_));
  });
  BondStepResult r;
  const int nx = plies[bi.upper].nx;
  for (int j = 0; j < ny; ++j) {
    if (!bi.row_new_debond[j]) continue;
    bi.row_new_debond[j] = 0;
    // The new debonded nodes of this row, in index order (deterministic).
    for (int n = j * nx; n < (j + 1) * nx; ++n) {
      if (bi.bonded[n] != 0.0 || bi.bond_area_m2[n] == 0.0) continue;
      bi.debonded_nodes.push_back(n);
      bi.debonded_area_m2 += bi.bond_area_m2[n];
      bi.bond_area_m2[n] = 0.0;  // counted once
      ++r.new_debonds;
    }
  }
  return r;
}

double BondStage::MergeLost(const BondedInterface& bi) { return bi.merge_lost_j; }

}  // namespace laminate::solver::internal
