// Bonds between two plies and delamination, SPEC §6, eq. (8).
//
// Bonded pairs (node n of the impact-side ply and node n of the next ply,
// coincident at the start) are put back together each step at the
// mass-weighted mean of their independently updated positions and velocities.
// Keeping them together takes the force m (d/2)/dt^2 on each; a bond breaks,
// for good, when the separation d exceeds
//     delta = f sigma_D A_bond dt^2 / m            (eq. 8, A_bond = L^2)
// with f = 1 as published (f = 2 is the reading where sigma_D is the stress
// that merging actually exerts; a scene option). As published, a bond is only
// tested when the distal node moves away from the impact ply (dz > 0; the
// projectile travels along +z); pushed into it, the pair is merged.
//
// What merging dissipates. A pair that was together moves, after merging,
// exactly as one node of mass m_a + m_b under F_a + F_b: central differences
// of that node conserve energy, so the kinetic energy "lost" by averaging the
// two free velocities (1/2 mu |F_a - F_b|^2 dt^2 / m^2, first order in dt over
// a run) is no dissipation and is not booked. A kinematic correction c of one
// node of the pair (the sphere's push-out, an inter-ply push) followed by the
// merge is an inelastic collision between the two nodes; in the ledger's
// staggered energy (see CorrectionEnergy in model.h) it removes
//   1/2 mu r . (c_a - c_b),   mu = m_a m_b/(m_a+m_b),  r = v_a - v_b,
// which is booked as merge loss.
#ifndef LAMINATE_SOLVER_BONDS_H_
#define LAMINATE_SOLVER_BONDS_H_

#include <vector>

#include "solver/model.h"
#include "solver/thread_pool.h"

namespace laminate::solver::internal {

struct BondStepResult {
  int new_debonds = 0;
};

class BondStage {
 public:
  BondStage(bool both_directions, int rows_per_task)
      : both_directions_(both_directions), rows_per_task_(rows_per_task) {}
  // `corrections`: kinematic corrections since the last merge (any plies).
  BondStepResult Apply(ThreadPool& pool, std::vector<PlyState>& plies, BondedInterface& bi,
                       const std::vector<const std::vector<VelocityCorrection>*>& corrections);
  // Joules lost in merges so far (modelled part), summed in row order.
  static double MergeLost(const BondedInterface& bi);

 private:
  void Rows(std::vector<PlyState>& plies, BondedInterface& bi, int j0, int j1);
  bool Breaks(const PlyState& a, const PlyState& b, const BondedInterface& bi, int n) const;
  double CorrectionLoss(const std::vector<PlyState>& plies, const BondedInterface& bi,
                        const std::vector<const std::vector<VelocityCorrection>*>& corrections);
  std::vector<int> touched_;
  std::vector<double> ca_, cb_;
  bool both_directions_;
  int rows_per_task_;
};

}  // namespace laminate::solver::internal

#endif  // LAMINATE_SOLVER_BONDS_H_
