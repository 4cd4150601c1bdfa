// Pictures as PNG bytes, drawn with PLplot's pngcairo driver. Pure: plain
// data in, bytes out; no files, no protos. Two shapes cover every figure of
// the service: an x-y chart (points and curves, linear or log axes) and a map
// of a field on a regular grid (a colour image with a colour bar).
#ifndef LAMINATE_PLOTS_FIGURE_H_
#define LAMINATE_PLOTS_FIGURE_H_

#include <string>
#include <vector>

#include "absl/status/statusor.h"

namespace laminate::plots {

// Pixel sizes accepted: large enough for the labels, small enough to bound
// the memory of a request.
inline constexpr int kMinSidePx = 200;
inline constexpr int kMaxSidePx = 4000;

struct Curve {
  std::string label;  // in the legend
  std::vector<double> x, y;
  bool points = false;  // markers at the data; otherwise a line through them
  int colour = 1;       // PLplot cmap0 index: 1 red, 3 green, 9 blue, 15 black ...
  int line_style = 1;   // PLplot pllsty: 1 solid, 2 short dashes, ...
  std::vector<std::string> point_labels;  // optional, one per point, written beside it
};

struct XYChart {
  std::string title, x_label, y_label;
  bool log_x = false, log_y = false;  // values <= 0 are left out on a log axis
  bool legend_right = false;          // legend in the top right corner (else left)
  std::vector<Curve> curves;
  int width_px = 800, height_px = 600;
};

// A scalar field on nx x ny nodes, row-major (value[j * nx + i]) at x from
// x_min to x_max, y from y_min to y_max (node centres).
struct FieldMap {
  std::string title, x_label = "x (mm)", y_label = "y (mm)", value_label;
  int nx = 0, ny = 0;
  double x_min = 0, x_max = 0, y_min = 0, y_max = 0;
  std::vector<double> value;
  bool two_colour = false;  // 0/1 data (bonded/debonded): two flat colours
  int width_px = 800, height_px = 700;
};

absl::StatusOr<std::string> RenderChart(const XYChart& chart);
absl::StatusOr<std::string> RenderMap(const FieldMap& map);

}  // namespace laminate::plots

#endif  // LAMINATE_PLOTS_FIGURE_H_
