// Inter-ply contact after debonding, SPEC §7. A debonded distal-ply node O
// must not pass through the impact-side ply. For each O: the nearest node P of
// the upper ply (a walk from last step's nearest over the four grid
// neighbours until no neighbour is nearer), then the four faces P-A_n-A_m
// around P; the face whose quadrant contains O's projection (alpha, beta >= 0
// in PR = alpha PA_n + beta PA_m) gives the normal n (towards the impact
// side). If OS = PO . n > 0, O has crossed: P moves along n by OS/2 and O the
// other way by OS/2. All corrections are gathered first and applied after
// every node was checked, as dv = du/dt.
//
// Cost: before each step, nodes that lie clearly behind the upper ply (more
// than a gap no node pair can close in one step) are left out, so a large
// delaminated area that has opened costs one distance check per node.
//
// Choice: R is O's projection along the face normal rather than along O's
// velocity ray (the ray is ill-defined for a node at rest or moving in plane);
// for a node that just crossed, both pick the same face.
#ifndef LAMINATE_SOLVER_PLY_CONTACT_H_
#define LAMINATE_SOLVER_PLY_CONTACT_H_

#include <cstdint>
#include <vector>

#include "solver/model.h"

namespace laminate::solver::internal {

class PlyContact {
 public:
  // Before the ply update: keep the velocities of the nodes it may correct.
  void BeforeStep(std::vector<PlyState>& plies, const BondedInterface& bi);
  // Returns the energy the corrections removed (modelled part).
  double Apply(std::vector<PlyState>& plies, BondedInterface& bi, double dt_s);
  // The corrections the last Apply() made.
  const std::vector<VelocityCorrection>& applied() const { return applied_; }

 private:
  struct Correction {
    int ply;
    int node;
    double ux, uy, uz;
  };
  std::vector<Correction> corrections_;
  std::vector<VelocityCorrection> applied_;
  std::vector<int32_t> active_;  // debonded nodes that may touch this step
  // Per grid node: the BeforeStep (stamp_) that last kept its velocities.
  std::vector<uint32_t> kept_;
  uint32_t stamp_ = 0;
};

}  // namespace laminate::solver::internal

#endif  // LAMINATE_SOLVER_PLY_CONTACT_H_
