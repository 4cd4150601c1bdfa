// The service's figures, from plain data (the adapters from protos live with
// the server): residual against impact velocity with the published eq. (12)
// curve and a Lambert-Jonas fit; error against run time (log-log) for a
// convergence study; maps of the deflection and of the delaminated bonds of
// one ply at a snapshot.
#ifndef LAMINATE_PLOTS_FIGURES_H_
#define LAMINATE_PLOTS_FIGURES_H_

#include <optional>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "plots/figure.h"

namespace laminate::plots {

struct ResidualPoint {
  double impact_m_s = 0, residual_m_s = 0;
  bool perforated = false;
};
// SPEC eq. (12): E_abs / E_imp = k E_imp^c (E in J), V_r = V_i sqrt(1 - E_abs/E_imp).
struct EnergyFractionLaw {
  double k = 26.637, c = -1.177;
  double projectile_mass_kg = 3.5e-3;
};
// Lambert-Jonas: V_r = a (V_i^p - V_bl^p)^(1/p) above V_bl, 0 below.
struct LambertJonas {
  double a = 1, p = 2, v_bl_m_s = 0;
};
struct ResidualFigure {
  std::string title = "Residual velocity";
  std::vector<ResidualPoint> points;
  std::optional<EnergyFractionLaw> published;  // eq. (12) as published
  std::optional<EnergyFractionLaw> fitted;     // eq. (12) refitted to the points (dashed)
  std::optional<LambertJonas> lambert_jonas;   // fitted to the points
  int width_px = 800, height_px = 600;
};
// V_r of eq. (12) at V_i (0 where the law absorbs all of it).
double EnergyFractionResidual(const EnergyFractionLaw& law, double impact_m_s);
double LambertJonasResidual(const LambertJonas& lj, double impact_m_s);
absl::StatusOr<std::string> RenderResidualFigure(const ResidualFigure& f);

struct ConvergencePoint {
  double wall_time_s = 0;
  double estimated_error = 0;  // against the Richardson estimate; <= 0: none
  double true_error = 0;       // against an exact answer; <= 0: none
  std::string label;           // e.g. "0.5 mm"
};
struct ConvergenceFigure {
  std::string title = "Error against run time", quantity = "quantity";
  // Legend of the estimated_error curve (e.g. a difference to the finest
  // level when there is no Richardson estimate).
  std::string estimated_label = "estimated (Richardson)";
  std::vector<ConvergencePoint> levels;
  int width_px = 800, height_px = 600;
};
absl::StatusOr<std::string> RenderConvergenceFigure(const ConvergenceFigure& f);

// One ply of a snapshot: nodes of the modelled part (x, y of the reference
// grid, row-major j * nx + i), as in result.proto's PlySnapshot.
struct PlyField {
  int nx = 0, ny = 0;
  std::vector<double> x_m, y_m;
  std::vector<double> value;  // deflection uz (m), or 1 = debonded / 0 = bonded
  // The modelled part is the x >= 0 half / the quarter: the figure mirrors it
  // to the full target.
  bool mirror_x = false, mirror_y = false;
};
struct MapFigure {
  std::string title;
  PlyField field;
  int width_px = 800, height_px = 700;
};
// Deflection in mm (the pyramid of the published figures).
absl::StatusOr<std::string> RenderDeflectionMap(const MapFigure& f);
// Debonded (1) / bonded (0) nodes (the diamond).
absl::StatusOr<std::string> RenderDelaminationMap(const MapFigure& f);

// The field mirrored to the full target (exposed for tests).
absl::StatusOr<FieldMap> FullTargetMap(const PlyField& field, double scale);

}  // namespace laminate::plots

#endif  // LAMINATE_PLOTS_FIGURES_H_
