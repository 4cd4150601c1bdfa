// One bonded pair's merge or break, SPEC §6 eq. (8): the helpers the bond
// stage (bonds.cc) and the fused update of a bonded stack (ply_update.cc)
// share, so that a pair gets the same bits on either path.
#ifndef LAMINATE_SOLVER_PAIR_MERGE_H_
#define LAMINATE_SOLVER_PAIR_MERGE_H_

#include "solver/model.h"

namespace laminate::solver::internal {

// Eq. (8): a separation (dx, dy, dz) of the distal node from its partner
// breaks the bond when it exceeds delta (d2max = delta^2), and only when the
// distal node moves away (dz > 0) unless both directions count. delta is the
// same for every node: a node on a symmetry plane has half the bond area and
// half the mass. Bitwise operators: the row loops vectorise.
[[gnu::always_inline]] inline bool SeparationBreaks(double dx, double dy, double dz, bool both,
                                                    double d2max) {
  return ((dz > 0.0) | both) & (dx * dx + dy * dy + dz * dz > d2max);
}

// The twelve arrays of a bonded pair's two nodes.
struct PairArrays {
  double* __restrict ax;
  double* __restrict ay;
  double* __restrict az;
  double* __restrict avx;
  double* __restrict avy;
  double* __restrict avz;
  double* __restrict bx;
  double* __restrict by;
  double* __restrict bz;
  double* __restrict bvx;
  double* __restrict bvy;
  double* __restrict bvz;
};

// From node `first` on (a row's arrays: index them by the node's place in it).
inline PairArrays Arrays(PlyState& a, PlyState& b, int first = 0) {
  return {a.x.data() + first,  a.y.data() + first,  a.z.data() + first,
          a.vx.data() + first, a.vy.data() + first, a.vz.data() + first,
          b.x.data() + first,  b.y.data() + first,  b.z.data() + first,
          b.vx.data() + first, b.vy.data() + first, b.vz.data() + first};
}

// Whether pair n's separation breaks its bond (eq. 8), were it bonded.
[[gnu::always_inline]] inline bool Opens(const PairArrays& p, int n, bool both, double d2max) {
  return SeparationBreaks(p.bx[n] - p.ax[n], p.by[n] - p.ay[n], p.bz[n] - p.az[n], both, d2max);
}

// A node's position and half-step velocity; a pair's mass-weighted mean.
struct NodeMotion {
  double x, y, z, vx, vy, vz;
};
[[gnu::always_inline]] inline NodeMotion WeightedMean(double ca, const NodeMotion& a, double cb,
                                                      const NodeMotion& b) {
  return {ca * a.x + cb * b.x,   ca * a.y + cb * b.y,   ca * a.z + cb * b.z,
          ca * a.vx + cb * b.vx, ca * a.vy + cb * b.vy, ca * a.vz + cb * b.vz};
}

// Pair n's mass-weighted mean position and velocity (weights ca, cb).
[[gnu::always_inline]] inline NodeMotion Mean(const PairArrays& p, double ca, double cb, int n) {
  return WeightedMean(ca, {p.ax[n], p.ay[n], p.az[n], p.avx[n], p.avy[n], p.avz[n]}, cb,
                      {p.bx[n], p.by[n], p.bz[n], p.bvx[n], p.bvy[n], p.bvz[n]});
}

}  // namespace laminate::solver::internal

#endif  // LAMINATE_SOLVER_PAIR_MERGE_H_
