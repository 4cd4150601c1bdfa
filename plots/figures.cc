#include "plots/figures.h"

#include <algorithm>
#include <cmath>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"

namespace laminate::plots {

double EnergyFractionResidual(const EnergyFractionLaw& law, double v) {
  const double e = 0.5 * law.projectile_mass_kg * v * v;
  if (!(e > 0)) return 0;
  const double fraction = law.k * std::pow(e, law.c);
  return fraction >= 1 ? 0.0 : v * std::sqrt(1 - fraction);
}

double LambertJonasResidual(const LambertJonas& lj, double v) {
  if (v <= lj.v_bl_m_s) return 0;
  return lj.a * std::pow(std::pow(v, lj.p) - std::pow(lj.v_bl_m_s, lj.p), 1 / lj.p);
}

absl::StatusOr<std::string> RenderResidualFigure(const ResidualFigure& f) {
  if (f.points.empty()) return absl::InvalidArgumentError("points: no run to plot");
  XYChart chart;
  chart.title = f.title;
  chart.x_label = "impact velocity V#di#u (m/s)";
  chart.y_label = "residual velocity V#dr#u (m/s)";
  chart.width_px = f.width_px, chart.height_px = f.height_px;
  double v0 = f.points.front().impact_m_s, v1 = v0;
  Curve perforated{"runs: perforated", {}, {}, true, 9}, stopped{"runs: stopped", {}, {}, true, 1};
  for (const ResidualPoint& p : f.points) {
    v0 = std::min(v0, p.impact_m_s), v1 = std::max(v1, p.impact_m_s);
    Curve& c = p.perforated ? perforated : stopped;
    c.x.push_back(p.impact_m_s), c.y.push_back(p.residual_m_s);
  }
  const double lo = std::max(0.0, v0 - 0.1 * (v1 - v0)), hi = v1 + 0.1 * (v1 - v0);
  auto sample = [&](auto fn, Curve c) {
    for (int i = 0; i <= 200; ++i) {
      const double v = lo + (hi - lo) * i / 200.0;
      c.x.push_back(v), c.y.push_back(fn(v));
    }
    return c;
  };
  if (f.published) {
    chart.curves.push_back(sample([&](double v) { return EnergyFractionResidual(*f.published, v); },
                                  Curve{absl::StrFormat("eq. (12) as published: k = %.5g, c = %.4g",
                                                        f.published->k, f.published->c),
                                        {}, {}, false, 15}));
  }
  if (f.fitted) {
    chart.curves.push_back(sample([&](double v) { return EnergyFractionResidual(*f.fitted, v); },
                                  Curve{absl::StrFormat("eq. (12) fitted: k = %.4g, c = %.4g", f.fitted->k,
                                                        f.fitted->c),
                                        {}, {}, false, 15, 2}));
  }
  if (f.lambert_jonas) {
    chart.curves.push_back(sample([&](double v) { return LambertJonasResidual(*f.lambert_jonas, v); },
                                  Curve{absl::StrFormat("Lambert-Jonas fit: V#dbl#u = %.1f m/s, p = %.2f",
                                                        f.lambert_jonas->v_bl_m_s, f.lambert_jonas->p),
                                        {}, {}, false, 3}));
  }
  if (!perforated.x.empty()) chart.curves.push_back(perforated);
  if (!stopped.x.empty()) chart.curves.push_back(stopped);
  return RenderChart(chart);
}

absl::StatusOr<std::string> RenderConvergenceFigure(const ConvergenceFigure& f) {
  if (f.levels.empty()) return absl::InvalidArgumentError("levels: no level to plot");
  XYChart chart;
  chart.title = f.title;
  chart.x_label = "wall time (s)";
  chart.y_label = absl::StrCat("error of ", f.quantity);
  chart.log_x = chart.log_y = true;
  chart.legend_right = true;  // errors fall to the right
  chart.width_px = f.width_px, chart.height_px = f.height_px;
  Curve est{f.estimated_label, {}, {}, false, 9}, tru{"true (exact answer)", {}, {}, false, 1};
  Curve est_pts{"", {}, {}, true, 9}, tru_pts{"", {}, {}, true, 1};
  bool any_estimate = false;  // labels go on one of the two curves
  for (const ConvergencePoint& p : f.levels) any_estimate |= p.wall_time_s > 0 && p.estimated_error > 0;
  for (const ConvergencePoint& p : f.levels) {
    if (p.wall_time_s > 0 && p.estimated_error > 0) {
      est.x.push_back(p.wall_time_s), est.y.push_back(p.estimated_error);
      est_pts.point_labels.push_back(p.label);
    }
    if (p.wall_time_s > 0 && p.true_error > 0) {
      tru.x.push_back(p.wall_time_s), tru.y.push_back(p.true_error);
      if (!any_estimate) tru_pts.point_labels.push_back(p.label);
    }
  }
  if (est.x.empty() && tru.x.empty()) {
    return absl::InvalidArgumentError("levels: no level has a positive wall time and error");
  }
  est_pts.x = est.x, est_pts.y = est.y, est_pts.label = "levels";
  tru_pts.x = tru.x, tru_pts.y = tru.y, tru_pts.label = "levels (exact)";
  for (Curve* c : {&est, &est_pts, &tru, &tru_pts})
    if (!c->x.empty()) chart.curves.push_back(*c);
  return RenderChart(chart);
}

absl::StatusOr<FieldMap> FullTargetMap(const PlyField& f, double scale) {
  const size_t n = static_cast<size_t>(f.nx) * f.ny;
  if (f.nx < 2 || f.ny < 2 || f.x_m.size() != n || f.y_m.size() != n || f.value.size() != n) {
    return absl::InvalidArgumentError(
        absl::StrCat("field: needs nx, ny >= 2 and nx * ny positions and values, got ", f.nx, " x ", f.ny,
                     ", ", f.x_m.size(), " x, ", f.y_m.size(), " y, ", f.value.size(), " values"));
  }
  // Mirrored: modelled node i = 0 lies on the plane, so the full grid has
  // 2 nx - 1 columns; column c maps to |c - (nx - 1)|.
  const int fx = f.mirror_x ? 2 * f.nx - 1 : f.nx, fy = f.mirror_y ? 2 * f.ny - 1 : f.ny;
  FieldMap m;
  m.nx = fx, m.ny = fy;
  m.value.resize(static_cast<size_t>(fx) * fy);
  for (int j = 0; j < fy; ++j) {
    const int sj = f.mirror_y ? std::abs(j - (f.ny - 1)) : j;
    for (int i = 0; i < fx; ++i) {
      const int si = f.mirror_x ? std::abs(i - (f.nx - 1)) : i;
      m.value[static_cast<size_t>(j) * fx + i] = scale * f.value[static_cast<size_t>(sj) * f.nx + si];
    }
  }
  const double x_last = 1e3 * f.x_m[f.nx - 1], y_last = 1e3 * f.y_m[(f.ny - 1) * static_cast<size_t>(f.nx)];
  m.x_min = f.mirror_x ? -x_last : 1e3 * f.x_m[0];
  m.x_max = x_last;
  m.y_min = f.mirror_y ? -y_last : 1e3 * f.y_m[0];
  m.y_max = y_last;
  return m;
}

absl::StatusOr<std::string> RenderDeflectionMap(const MapFigure& f) {
  absl::StatusOr<FieldMap> m = FullTargetMap(f.field, 1e3);
  if (!m.ok()) return m.status();
  m->title = f.title;
  m->value_label = "deflection (mm)";
  m->width_px = f.width_px, m->height_px = f.height_px;
  return RenderMap(*m);
}

absl::StatusOr<std::string> RenderDelaminationMap(const MapFigure& f) {
  absl::StatusOr<FieldMap> m = FullTargetMap(f.field, 1.0);
  if (!m.ok()) return m.status();
  m->title = f.title;
  m->value_label = "debonded";
  m->two_colour = true;
  m->width_px = f.width_px, m->height_px = f.height_px;
  return RenderMap(*m);
}

}  // namespace laminate::plots
