#include "solver/ply_update.h"

#include <algorithm>
#include <cstring>

#include "solver/bonds.h"

namespace laminate::solver::internal {
namespace {

// Elements of row j of the y set join rows j and j+1.
void YRow(PlyState& p, int j, ElementRowFn fn, double dt, double* f) {
  const int nx = p.nx;
  const int a = j * nx, b = a + nx;
  ElementEnds ends{p.x.data() + a, p.y.data() + a, p.z.data() + a,
                   p.x.data() + b, p.y.data() + b, p.z.data() + b};
  fn(p.ey, j, j * nx, nx, ends, dt, f, f + nx, f + 2 * nx);
}

// Elements of row j of the x set join nodes i and i+1 of row j. `f` is padded:
// f[-1] and f[nx-1] stay 0 (no element beyond the row ends).
void XRow(PlyState& p, int j, ElementRowFn fn, double dt, double* f, int stride) {
  const int nx = p.nx;
  const int a = j * nx;
  ElementEnds ends{p.x.data() + a,     p.y.data() + a,     p.z.data() + a,
                   p.x.data() + a + 1, p.y.data() + a + 1, p.z.data() + a + 1};
  fn(p.ex, j, j * (nx - 1), nx - 1, ends, dt, f, f + stride, f + 2 * stride);
}

// eqs. (3), (2), (1) for the nodes of row j. fxe: forces of x-elements on
// their b end (padded); fy_below / fy_above: y-elements under and over the row.
void NodeRow(PlyState& p, int j, const double* fxe, int stride, const double* fy_below,
             const double* fy_above, double dt) {
  const int nx = p.nx;
  const int o = j * nx;
  double* __restrict x = p.x.data() + o;
  double* __restrict y = p.y.data() + o;
  double* __restrict z = p.z.data() + o;
  double* __restrict vx = p.vx.data() + o;
  double* __restrict vy = p.vy.data() + o;
  double* __restrict vz = p.vz.data() + o;
  const double* __restrict dtm = p.dt_over_m.data() + o;
  const double* __restrict ex = fxe;
  const double* __restrict ey = fxe + stride;
  const double* __restrict ez = fxe + 2 * stride;
  const double* __restrict bx = fy_below;
  const double* __restrict by = fy_below + nx;
  const double* __restrict bz = fy_below + 2 * nx;
  const double* __restrict ax = fy_above;
  const double* __restrict ay = fy_above + nx;
  const double* __restrict az = fy_above + 2 * nx;
#pragma GCC ivdep
  for (int i = 0; i < nx; ++i) {
    const double fx = ex[i - 1] - ex[i] + bx[i] - ax[i];
    const double fy = ey[i - 1] - ey[i] + by[i] - ay[i];
    const double fz = ez[i - 1] - ez[i] + bz[i] - az[i];
    vx[i] += fx * dtm[i];
    vy[i] += fy * dtm[i];
    vz[i] += fz * dtm[i];
    x[i] += vx[i] * dt;
    y[i] += vy[i] * dt;
    z[i] += vz[i] * dt;
  }
  // Mirror planes: no motion across them (SPEC §3, symmetry).
  if (p.sym_x) {
    vx[0] = 0.0;
    x[0] = 0.0;
  }
  if (p.sym_y && j == 0) {
    for (int i = 0; i < nx; ++i) {
      vy[i] = 0.0;
      y[i] = 0.0;
    }
  }
}

}  // namespace

void PlyUpdater::Init(std::vector<PlyState>* plies, std::vector<BondedInterface>* interfaces,
                      bool fuse_bonds, bool bond_both_directions, int blocks_per_ply) {
  plies_ = plies;
  interfaces_ = interfaces;
  bond_both_directions_ = bond_both_directions;
  plans_.assign(plies->size(), {});
  blocks_.clear();
  // Groups: runs of plies joined by bonded interfaces on the same grid.
  std::vector<int> joined(plies->size(), 0);  // ply k is bonded to ply k + 1
  for (BondedInterface& bi : *interfaces) {
    const PlyState& a = (*plies)[bi.upper];
    const PlyState& b = (*plies)[bi.upper + 1];
    bi.fused = fuse_bonds && bi.has_bonds && a.nx == b.nx && a.ny == b.ny;
    if (bi.fused) joined[bi.upper] = 1;
  }
  size_t max_nx = 0;
  for (size_t k = 0; k < plies->size(); ++k) {
    PlyState& p = (*plies)[k];
    for (int e = 0; e < 2; ++e) {
      plans_[k].x_fn[e] = SelectElementRow(p.ex, e == 1);
      plans_[k].y_fn[e] = SelectElementRow(p.ey, e == 1);
    }
    max_nx = std::max(max_nx, static_cast<size_t>(p.nx));
  }
  for (size_t k0 = 0; k0 < plies->size();) {
    size_t k1 = k0 + 1;
    while (k1 < plies->size() && joined[k1 - 1]) ++k1;
    const int group = static_cast<int>(k1 - k0);
    const int ny = (*plies)[k0].ny;
    // As many blocks per group as its plies would have had on their own (the
    // threads take blocks as they come free, which evens out a thread the host
    // slows), and at least 8 rows a block: thin blocks cost more in pre-pass
    // than they gain.
    const int wanted = blocks_per_ply == 1 ? 1 : blocks_per_ply * group;
    const int nb = std::max(1, std::min(wanted, ny / 8));
    for (int b = 0; b < nb; ++b) {
      Block blk{static_cast<int>(k0), group, ny * b / nb, ny * (b + 1) / nb};
      blocks_.push_back(blk);
      if (b + 1 < nb) {
        for (size_t k = k0; k < k1; ++k) {
          plans_[k].boundary_rows.push_back(blk.j1 - 1);
          plans_[k].boundary_force.emplace_back(3 * (*plies)[k].nx, 0.0);
        }
      }
    }
    k0 = k1;
  }
  boundary_.clear();
  for (size_t k = 0; k < plans_.size(); ++k)
    for (size_t b = 0; b < plans_[k].boundary_rows.size(); ++b)
      boundary_.push_back({static_cast<int>(k), static_cast<int>(b)});
  scratch_.assign(blocks_.size(), {});
  for (size_t i = 0; i < blocks_.size(); ++i) {
    scratch_[i].resize(blocks_[i].plies);
    for (auto& s : scratch_[i]) {
      const size_t n = 3 * (max_nx + 1);
      s.fx.assign(n, 0.0);
      s.fy_a.assign(n, 0.0);
      s.fy_b.assign(n, 0.0);
      s.zeros.assign(n, 0.0);
    }
  }
}

const double* PlyUpdater::BoundaryForce(int ply, int row) const {
  const PlyPlan& plan = plans_[ply];
  for (size_t b = 0; b < plan.boundary_rows.size(); ++b)
    if (plan.boundary_rows[b] == row) return plan.boundary_force[b].data();
  return nullptr;
}

void PlyUpdater::Row(int ply, int j, const Block& b, Scratch& s, double dt, bool energy) {
  PlyState& p = (*plies_)[ply];
  const PlyPlan& plan = plans_[ply];
  const int nx = p.nx;
  const int stride = nx + 1;
  // fx padded by one zero in front of each component: element -1 is absent.
  double* fx = s.fx.data() + 1;
  if (j == b.j0) {
    fx[nx - 1] = fx[stride + nx - 1] = fx[2 * stride + nx - 1] = 0.0;
    fx[-1] = fx[stride - 1] = fx[2 * stride - 1] = 0.0;
    s.below = b.j0 == 0 ? s.zeros.data() : BoundaryForce(ply, b.j0 - 1);
    s.next_own = 0;
  }
  XRow(p, j, plan.x_fn[energy], dt, fx, stride);
  const double* above;
  if (j == p.ny - 1) {
    above = s.zeros.data();
  } else if (j == b.j1 - 1) {
    above = BoundaryForce(ply, j);
  } else {
    double* buf = s.next_own == 0 ? s.fy_a.data() : s.fy_b.data();
    s.next_own ^= 1;
    YRow(p, j, plan.y_fn[energy], dt, buf);
    above = buf;
  }
  NodeRow(p, j, fx, stride, s.below, above, dt);
  s.below = above;
}

void PlyUpdater::RunBlock(const Block& b, std::vector<Scratch>& s, double dt, bool energy) {
  for (int j = b.j0; j < b.j1; ++j) {
    for (int g = 0; g < b.plies; ++g) Row(b.ply0 + g, j, b, s[g], dt, energy);
    // Row j of every ply has moved: merge its bonded pairs.
    for (int g = 0; g + 1 < b.plies; ++g) {
      BondedInterface& bi = (*interfaces_)[b.ply0 + g];
      MergeBondedRow((*plies_)[bi.upper], (*plies_)[bi.upper + 1], bi, bond_both_directions_, j);
    }
  }
}

void PlyUpdater::Step(ThreadPool& pool, double dt, bool energy) {
  // Pre-pass: y-elements between blocks, from positions no block has moved.
  // Each row alone, so over the pool (the same bits on any thread).
  if (!boundary_.empty()) {
    pool.ParallelFor(static_cast<int>(boundary_.size()), [&](int i) {
      const auto [k, b] = boundary_[i];
      PlyPlan& plan = plans_[k];
      YRow((*plies_)[k], plan.boundary_rows[b], plan.y_fn[energy], dt, plan.boundary_force[b].data());
    });
  }
  pool.ParallelFor(static_cast<int>(blocks_.size()),
                   [&](int i) { RunBlock(blocks_[i], scratch_[i], dt, energy); });
}

}  // namespace laminate::solver::internal
