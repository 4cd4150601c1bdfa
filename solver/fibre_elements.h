// Element forces of one row of a 1-D element set (fibre, yarn or resin),
// SPEC §4: strain from the current node positions, the constitutive law,
// tension only, failure. The law and its options are template parameters,
// chosen once per element set by the builder (no per-element branching on
// what a scene enables).
#ifndef LAMINATE_SOLVER_FIBRE_ELEMENTS_H_
#define LAMINATE_SOLVER_FIBRE_ELEMENTS_H_

#include "solver/model.h"

namespace laminate::solver::internal {

// Node coordinates of the two ends of `n` consecutive elements.
struct ElementEnds {
  const double *ax, *ay, *az;
  const double *bx, *by, *bz;
};

// Writes the force vector each element applies to its end b (the opposite acts
// on end a) into fx/fy/fz[0..n), updates the element state, and adds the row's
// viscous work and (when `energy`) stored energy into set.rows[row]. Elements
// over their strength are flagged failed after their force is applied (the
// published step order: failure check at the end of the step).
using ElementRowFn = void (*)(ElementSet& set, int row, int first_element, int n,
                              const ElementEnds& ends, double dt_s, double* fx,
                              double* fy, double* fz);

// Picks the kernel for a set's law and options. `energy` adds stored energy.
ElementRowFn SelectElementRow(const ElementSet& set, bool energy);

// The names of the physics a set runs, for Summary.modules.
const char* ElementSetModuleName(const ElementSet& set);

}  // namespace laminate::solver::internal

#endif  // LAMINATE_SOLVER_FIBRE_ELEMENTS_H_
