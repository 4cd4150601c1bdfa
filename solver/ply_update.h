// The ply stage of a step (SPEC §2, eqs. 1-3): element forces from the current
// positions, then a_t = F/m, v += a dt, u += v dt, row by row. Rows are
// processed in blocks (one per thread); the y-elements that join two blocks are
// computed first, in a serial pre-pass, so a block never reads a row another
// block has already moved.
#ifndef LAMINATE_SOLVER_PLY_UPDATE_H_
#define LAMINATE_SOLVER_PLY_UPDATE_H_

#include <vector>

#include "solver/fibre_elements.h"
#include "solver/model.h"
#include "solver/thread_pool.h"

namespace laminate::solver::internal {

class PlyUpdater {
 public:
  // `blocks_per_ply`: row blocks per ply (the thread count).
  void Init(std::vector<PlyState>* plies, int blocks_per_ply);
  // One step of every ply. `energy`: also record stored energy per row.
  void Step(ThreadPool& pool, double dt_s, bool energy);

 private:
  struct Block {
    int ply = 0, j0 = 0, j1 = 0;
  };
  struct PlyPlan {
    ElementRowFn x_fn[2] = {nullptr, nullptr};  // [energy]
    ElementRowFn y_fn[2] = {nullptr, nullptr};
    std::vector<int> boundary_rows;          // y-element rows between blocks
    std::vector<std::vector<double>> boundary_force;  // 3*nx each
  };
  struct Scratch {
    std::vector<double> fx, fy_a, fy_b, zeros;  // 3 * (nx + 1)
  };

  void RunBlock(const Block& b, Scratch& s, double dt, bool energy);
  const double* BoundaryForce(int ply, int row) const;

  std::vector<PlyState>* plies_ = nullptr;
  std::vector<PlyPlan> plans_;
  std::vector<Block> blocks_;
  std::vector<Scratch> scratch_;
};

}  // namespace laminate::solver::internal

#endif  // LAMINATE_SOLVER_PLY_UPDATE_H_
