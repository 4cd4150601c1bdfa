// The Lambert-Jonas residual-velocity law
//     V_r = a (V_i^p - V_bl^p)^(1/p)   for V_i > V_bl, 0 below,
// fitted by nonlinear least squares (Levenberg-Marquardt from several
// starts of p and V_bl; the best sum of squares wins) to perforating shots.
#ifndef LAMINATE_SERVER_STUDIES_ANALYSIS_LAMBERT_JONAS_H_
#define LAMINATE_SERVER_STUDIES_ANALYSIS_LAMBERT_JONAS_H_

#include <vector>

#include "server/studies/analysis/fit_result.h"

namespace laminate::studies {

double LambertJonas(double a, double p, double v_bl, double v_i);

// Parameters in order a, p, v_bl_m_s. Needs >= 3 points with v_r > 0;
// `highest_stop_m_s` (0 when unknown) is a lower bound for V_bl (a shot there
// did not perforate). Bounds: 0 < a <= 1.5, 1 <= p <= 10,
// highest_stop <= V_bl < min V_i.
FitResult FitLambertJonas(const std::vector<double>& v_i, const std::vector<double>& v_r,
                          double highest_stop_m_s = 0);

}  // namespace laminate::studies

#endif  // LAMINATE_SERVER_STUDIES_ANALYSIS_LAMBERT_JONAS_H_
