// SPEC eq. (12): the energy-fraction power law E_abs / E_imp = k E_imp^c
// (E in J), fitted as a straight line in log-log coordinates (linear least
// squares of ln(E_abs/E_imp) on ln E_imp). Residuals are reported in the
// fraction itself (model - data).
#ifndef LAMINATE_SERVER_STUDIES_ANALYSIS_ENERGY_FRACTION_H_
#define LAMINATE_SERVER_STUDIES_ANALYSIS_ENERGY_FRACTION_H_

#include <vector>

#include "server/studies/analysis/fit_result.h"

namespace laminate::studies {

// Parameters k, c. Points with a fraction outside (0, 1] are refused (the
// law describes perforating shots, whose absorbed energy is a part of the
// impact energy); needs >= 2 distinct impact energies.
FitResult FitEnergyFraction(const std::vector<double>& impact_energy_j,
                            const std::vector<double>& absorbed_energy_j);

}  // namespace laminate::studies

#endif  // LAMINATE_SERVER_STUDIES_ANALYSIS_ENERGY_FRACTION_H_
