#include "solver/bonds.h"

#include <algorithm>

#include "solver/pair_merge.h"
#include "solver/select_bits.h"

namespace laminate::solver::internal {

namespace {

// Every pair of [n0, n1) merged (all bonded, none breaking: the common row),
// without selects. kHalf: both weights are 1/2 (equal masses), not loaded.
template <bool kHalf>
void MergeAll(const PairArrays& p, const double* __restrict wa, const double* __restrict wb,
              int n0, int n1) {
#pragma GCC ivdep
  for (int n = n0; n < n1; ++n) {
    const NodeMotion m = Mean(p, kHalf ? 0.5 : wa[n], kHalf ? 0.5 : wb[n], n);
    p.ax[n] = m.x, p.bx[n] = m.x;
    p.ay[n] = m.y, p.by[n] = m.y;
    p.az[n] = m.z, p.bz[n] = m.z;
    p.avx[n] = m.vx, p.bvx[n] = m.vx;
    p.avy[n] = m.vy, p.bvy[n] = m.vy;
    p.avz[n] = m.vz, p.bvz[n] = m.vz;
  }
}

// Pair n, if `is_bonded`: broken (eq. 8; the nodes left as they are) or merged
// at the mass-weighted mean (returns true). Branch-free, so that the row loop
// vectorises: every pair is merged or kept by a select. The row pass and the
// deferred pass both run this, so a pair gets the same bits in either.
// ca, cb: the pair's merge weights.
[[gnu::always_inline]] inline bool MergeOrBreak(const PairArrays& p, double ca, double cb, int n,
                                                bool is_bonded, bool both, double d2max) {
  const bool breaks = is_bonded & Opens(p, n, both, d2max);
  const bool merge = is_bonded & !breaks;
  const NodeMotion m = Mean(p, ca, cb, n);
  p.ax[n] = SelectBits(merge, m.x, p.ax[n]), p.bx[n] = SelectBits(merge, m.x, p.bx[n]);
  p.ay[n] = SelectBits(merge, m.y, p.ay[n]), p.by[n] = SelectBits(merge, m.y, p.by[n]);
  p.az[n] = SelectBits(merge, m.z, p.az[n]), p.bz[n] = SelectBits(merge, m.z, p.bz[n]);
  p.avx[n] = SelectBits(merge, m.vx, p.avx[n]), p.bvx[n] = SelectBits(merge, m.vx, p.bvx[n]);
  p.avy[n] = SelectBits(merge, m.vy, p.avy[n]), p.bvy[n] = SelectBits(merge, m.vy, p.bvy[n]);
  p.avz[n] = SelectBits(merge, m.vz, p.avz[n]), p.bvz[n] = SelectBits(merge, m.vz, p.bvz[n]);
  return merge;
}

// Pairs [n0, n1) merged or broken, the deferred ones (bonded = 2) left as
// they are; returns whether a bond broke. kHalf: as MergeAll.
template <bool kHalf>
int MergeOrBreakRow(const PairArrays& p, const double* __restrict wa, const double* __restrict wb,
                    double* __restrict bonded, int n0, int n1, bool both, double d2max) {
  int broke = 0;
#pragma GCC ivdep
  for (int n = n0; n < n1; ++n) {
    const double state = bonded[n];
    const bool is_bonded = state == 1.0;
    const bool merged = MergeOrBreak(p, kHalf ? 0.5 : wa[n], kHalf ? 0.5 : wb[n], n, is_bonded,
                                     both, d2max);
    broke |= static_cast<int>(is_bonded) & static_cast<int>(!merged);
    bonded[n] = SelectBits(state == 2.0, 2.0, merged ? 1.0 : 0.0);
  }
  return broke;
}

// Before any parallel use (Defer, or Apply's own pass). Equal masses (every
// weight 1/2, the common stack) store no weights: 16 B per pair that no pass
// would read.
void EnsureMergeWeights(const PlyState& a, const PlyState& b, BondedInterface& bi) {
  if (bi.merge_weights_ready) return;
  bi.merge_weights_ready = true;
  const size_t pairs = static_cast<size_t>(a.nodes());
  // The same two divisions the merge did per step: the same bits.
  bi.merge_weights_half = true;
  for (size_t n = 0; n < pairs && bi.merge_weights_half; ++n) {
    const double w = a.mass[n] + b.mass[n];
    bi.merge_weights_half = a.mass[n] / w == 0.5 && b.mass[n] / w == 0.5;
  }
  if (bi.merge_weights_half) return;
  bi.merge_wa.resize(pairs);
  bi.merge_wb.resize(pairs);
  for (size_t n = 0; n < pairs; ++n) {
    const double w = a.mass[n] + b.mass[n];
    bi.merge_wa[n] = a.mass[n] / w;
    bi.merge_wb[n] = b.mass[n] / w;
  }
}

}  // namespace

bool BondStage::Breaks(const PlyState& a, const PlyState& b, const BondedInterface& bi,
                       int n) const {
  return SeparationBreaks(b.x[n] - a.x[n], b.y[n] - a.y[n], b.z[n] - a.z[n], both_directions_,
                          bi.delta_debond_m * bi.delta_debond_m);
}

void MergeBondedRow(PlyState& a, PlyState& b, BondedInterface& bi, bool both_directions, int j) {
  const PairArrays p = Arrays(a, b);
  const double d2max = bi.delta_debond_m * bi.delta_debond_m;
  const double* __restrict wa = bi.merge_wa.data();
  const double* __restrict wb = bi.merge_wb.data();
  double* __restrict bonded = bi.bonded.data();
  const int n0 = j * a.nx, n1 = n0 + a.nx;
  // Most rows are bonded throughout and open nowhere: checked first (cheap),
  // then merged without selects. The same arithmetic, so the same bits.
  int whole = 1;
#pragma GCC ivdep
  for (int n = n0; n < n1; ++n)
    whole &= static_cast<int>(bonded[n] == 1.0) & static_cast<int>(!Opens(p, n, both_directions, d2max));
  if (whole) {
    if (bi.merge_weights_half)
      MergeAll<true>(p, wa, wb, n0, n1);
    else
      MergeAll<false>(p, wa, wb, n0, n1);
    return;
  }
  const int broke = bi.merge_weights_half
                       ? MergeOrBreakRow<true>(p, wa, wb, bonded, n0, n1, both_directions, d2max)
                       : MergeOrBreakRow<false>(p, wa, wb, bonded, n0, n1, both_directions, d2max);
  if (broke) bi.row_new_debond[j] = 1;
}

void BondStage::Defer(const std::vector<PlyState>& plies, BondedInterface& bi,
                      const std::vector<SearchWindow>& windows,
                      const std::vector<const std::vector<VelocityCorrection>*>& corrections,
                      const BondedInterface* above) {
  EnsureMergeWeights(plies[bi.upper], plies[bi.upper + 1], bi);
  bi.deferred.clear();
  if (!bi.fused) return;
  const int nx = plies[bi.upper].nx;
  auto defer = [&](int n) {
    if (bi.bonded[n] != 1.0) return;
    bi.bonded[n] = 2.0;
    bi.deferred.push_back(n);
  };
  for (const SearchWindow& w : windows) {
    if (w.ply != bi.upper && w.ply != bi.upper + 1) continue;
    for (int j = w.j0; j <= w.j1; ++j)
      for (int i = w.i0; i <= w.i1; ++i) defer(j * nx + i);
  }
  for (const auto* list : corrections)
    for (const VelocityCorrection& c : *list)
      if (c.ply == bi.upper || c.ply == bi.upper + 1) defer(c.node);
  // A pair of the interface above deferred: its merge, after the push-out,
  // moves this interface's upper node, so this pair's merge must come after
  // it too (one pass merges the interfaces in stack order).
  if (above != nullptr && above->fused && above->upper + 1 == bi.upper)
    for (int n : above->deferred) defer(n);
}

double BondStage::CorrectionLoss(
    const std::vector<PlyState>& plies, const BondedInterface& bi,
    const std::vector<const std::vector<VelocityCorrection>*>& corrections) {
  // The corrections of bonded pairs' nodes, gathered by pair: a list sorted
  // by node, each node's corrections in the order they were made (the sums
  // below add them in that order). A few hundred a step, against a dense
  // array of 6 doubles per pair (24 B per node, written in full once).
  gathered_.clear();
  for (const auto* list : corrections) {
    for (const VelocityCorrection& c : *list) {
      if (c.ply != bi.upper && c.ply != bi.upper + 1) continue;
      if (bi.bonded[c.node] == 0.0) continue;
      gathered_.push_back({c.node, c.ply == bi.upper, c.dvx, c.dvy, c.dvz});
    }
  }
  std::stable_sort(gathered_.begin(), gathered_.end(),
                   [](const Gathered& l, const Gathered& r) { return l.node < r.node; });
  const PlyState& a = plies[bi.upper];
  const PlyState& b = plies[bi.upper + 1];
  double lost = 0.0;
  for (size_t k = 0; k < gathered_.size();) {
    const int n = gathered_[k].node;
    double pa[3] = {0.0, 0.0, 0.0}, pb[3] = {0.0, 0.0, 0.0};
    for (; k < gathered_.size() && gathered_[k].node == n; ++k) {
      const Gathered& g = gathered_[k];
      double* dst = g.upper ? pa : pb;
      dst[0] += g.dv[0], dst[1] += g.dv[1], dst[2] += g.dv[2];
    }
    if (!Breaks(a, b, bi, n)) {
      const double mu = a.mass[n] * b.mass[n] / (a.mass[n] + b.mass[n]);
      const double rx = a.vx[n] - b.vx[n], ry = a.vy[n] - b.vy[n], rz = a.vz[n] - b.vz[n];
      lost += 0.5 * mu * (rx * (pa[0] - pb[0]) + ry * (pa[1] - pb[1]) + rz * (pa[2] - pb[2]));
    }
  }
  return lost;
}

BondStepResult BondStage::Apply(
    ThreadPool& pool, std::vector<PlyState>& plies, BondedInterface& bi,
    const std::vector<const std::vector<VelocityCorrection>*>& corrections) {
  bi.merge_lost_j += CorrectionLoss(plies, bi, corrections);
  PlyState& a = plies[bi.upper];
  PlyState& b = plies[bi.upper + 1];
  const int ny = a.ny;
  if (bi.fused) {
    // The deferred pairs, in the order they were marked (each pair is alone:
    // the order does not change a bit).
    const PairArrays p = Arrays(a, b);
    const double d2max = bi.delta_debond_m * bi.delta_debond_m;
    for (int n : bi.deferred) {
      const bool merged =
          bi.merge_weights_half
              ? MergeOrBreak(p, 0.5, 0.5, n, true, both_directions_, d2max)
              : MergeOrBreak(p, bi.merge_wa[n], bi.merge_wb[n], n, true, both_directions_, d2max);
      if (!merged) bi.row_new_debond[n / a.nx] = 1;
      bi.bonded[n] = merged ? 1.0 : 0.0;
    }
    bi.deferred.clear();
  } else {
    EnsureMergeWeights(a, b, bi);
    const int tasks = (ny + rows_per_task_ - 1) / rows_per_task_;
    pool.ParallelFor(tasks, [&](int t) {
      for (int j = t * rows_per_task_; j < std::min(ny, (t + 1) * rows_per_task_); ++j)
        MergeBondedRow(a, b, bi, both_directions_, j);
    });
  }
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
