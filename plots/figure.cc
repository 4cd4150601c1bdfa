#include "plots/figure.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <mutex>

#include "absl/strings/str_cat.h"
#include "plplot/plplot.h"

namespace laminate::plots {
namespace {

// Hershey glyph 840: a filled circle (PLplot's plpoin code 17).
constexpr const char* kPointGlyph = "#(840)";

// PLplot keeps its streams in process-wide state and is not thread safe:
// one figure at a time in this process.
std::mutex& PlplotMutex() {
  static std::mutex mu;
  return mu;
}

absl::Status CheckSize(int w, int h) {
  if (w < kMinSidePx || w > kMaxSidePx || h < kMinSidePx || h > kMaxSidePx) {
    return absl::InvalidArgumentError(absl::StrCat("width_px, height_px: must be in [", kMinSidePx,
                                                   ", ", kMaxSidePx, "], got ", w, " x ", h));
  }
  return absl::OkStatus();
}

// One PLplot stream writing a PNG into memory (open_memstream), white
// background, black frame and labels.
class PngStream {
 public:
  PngStream(int w, int h) : lock_(PlplotMutex()) {
    file_ = open_memstream(&buf_, &size_);
    plmkstrm(&stream_);
    plsstrm(stream_);
    plsdev("pngcairo");
    plsfile(file_);
    plspage(0, 0, w, h, 0, 0);
    plscolbg(255, 255, 255);
    plinit();
    plscol0(15, 0, 0, 0);  // index 15: black (foreground on white)
    plscol0(3, 0, 140, 0);  // index 3: a green that reads on white
    plcol0(15);
    plschr(0, 0.9);
  }
  ~PngStream() {
    if (!ended_) End();
    free(buf_);
  }
  std::string End() {
    // plend1 writes the PNG and closes the stream it was given (plP_tidy
    // fcloses OutFile), which sets buf_ and size_ of the memory stream.
    plend1();
    ended_ = true;
    file_ = nullptr;
    return std::string(buf_, size_);
  }

 private:
  std::lock_guard<std::mutex> lock_;
  FILE* file_ = nullptr;
  char* buf_ = nullptr;
  size_t size_ = 0;
  PLINT stream_ = 0;
  bool ended_ = false;
};

}  // namespace

absl::StatusOr<std::string> RenderChart(const XYChart& chart) {
  if (absl::Status s = CheckSize(chart.width_px, chart.height_px); !s.ok()) return s;
  // Axis ranges over every finite (and, on log axes, positive) value.
  double x0 = std::numeric_limits<double>::infinity(), x1 = -x0, y0 = x0, y1 = -x0;
  std::vector<std::vector<PLFLT>> xs(chart.curves.size()), ys(chart.curves.size());
  std::vector<std::vector<std::string>> texts_at(chart.curves.size());
  for (size_t c = 0; c < chart.curves.size(); ++c) {
    const Curve& cv = chart.curves[c];
    if (cv.x.size() != cv.y.size()) {
      return absl::InvalidArgumentError(absl::StrCat("curves[", c, "]: ", cv.x.size(), " x values but ",
                                                     cv.y.size(), " y values"));
    }
    for (size_t i = 0; i < cv.x.size(); ++i) {
      double x = cv.x[i], y = cv.y[i];
      if (!std::isfinite(x) || !std::isfinite(y)) continue;
      if (chart.log_x) {
        if (x <= 0) continue;
        x = std::log10(x);
      }
      if (chart.log_y) {
        if (y <= 0) continue;
        y = std::log10(y);
      }
      xs[c].push_back(x), ys[c].push_back(y);
      texts_at[c].push_back(i < cv.point_labels.size() ? cv.point_labels[i] : std::string());
      x0 = std::min(x0, x), x1 = std::max(x1, x), y0 = std::min(y0, y), y1 = std::max(y1, y);
    }
  }
  if (!std::isfinite(x0)) return absl::InvalidArgumentError("curves: no finite point to draw");
  auto pad = [](double& lo, double& hi, bool log) {
    const double span = hi - lo;
    const double p = span > 0 ? 0.05 * span : (log ? 0.5 : std::max(1.0, std::abs(lo) * 0.1));
    lo -= p, hi += p;
  };
  pad(x0, x1, chart.log_x);
  pad(y0, y1, chart.log_y);
  // A log axis spanning less than a decade would show at most one label:
  // widen it to the enclosing decades.
  if (chart.log_x && x1 - x0 < 1) x0 = std::floor(x0), x1 = std::ceil(x1);
  if (chart.log_y && y1 - y0 < 1) y0 = std::floor(y0), y1 = std::ceil(y1);
  if (chart.log_x && x1 - x0 < 1) x1 = x0 + 1;
  if (chart.log_y && y1 - y0 < 1) y1 = y0 + 1;

  PngStream png(chart.width_px, chart.height_px);
  pladv(0);
  plvpor(0.12, 0.95, 0.12, 0.90);
  plwind(x0, x1, y0, y1);
  plcol0(15);
  const char* xopt = chart.log_x ? "bcnstl" : "bcnst";
  const char* yopt = chart.log_y ? "bcnstlv" : "bcnstv";
  plbox(xopt, 0.0, 0, yopt, 0.0, 0);
  pllab(chart.x_label.c_str(), chart.y_label.c_str(), chart.title.c_str());
  std::vector<PLINT> opt, colours, styles, symbols_colours;
  std::vector<PLFLT> widths, scales;
  std::vector<PLINT> numbers;
  std::vector<const char*> texts, symbols;
  for (size_t c = 0; c < chart.curves.size(); ++c) {
    const Curve& cv = chart.curves[c];
    plcol0(cv.colour);
    if (!xs[c].empty()) {
      if (cv.points) {
        // The same glyph as in the legend.
        plschr(0, 1.2);
        plstring(static_cast<PLINT>(xs[c].size()), xs[c].data(), ys[c].data(), kPointGlyph);
        plschr(0, 0.9);
        // Labels a little right of and above each point.
        const double dx = 0.015 * (x1 - x0), dy = 0.02 * (y1 - y0);
        for (size_t i = 0; i < xs[c].size(); ++i) {
          if (!texts_at[c][i].empty()) plptex(xs[c][i] + dx, ys[c][i] + dy, 1, 0, 0, texts_at[c][i].c_str());
        }
      } else {
        plwidth(2.0);
        pllsty(cv.line_style);
        plline(static_cast<PLINT>(xs[c].size()), xs[c].data(), ys[c].data());
        pllsty(1);
        plwidth(1.0);
      }
    }
    opt.push_back(cv.points ? PL_LEGEND_SYMBOL : PL_LEGEND_LINE);
    colours.push_back(cv.colour);
    styles.push_back(cv.line_style);
    widths.push_back(2.0);
    symbols_colours.push_back(cv.colour);
    scales.push_back(1.2);
    numbers.push_back(1);
    texts.push_back(cv.label.c_str());
    symbols.push_back(kPointGlyph);
  }
  if (!chart.curves.empty()) {
    PLFLT lw, lh;
    const PLINT n = static_cast<PLINT>(chart.curves.size());
    std::vector<PLINT> text_colours(n, 15), box_colours(n, 0), patterns(n, 0);
    std::vector<PLFLT> box_scales(n, 1.0), box_widths(n, 1.0);
    plcol0(15);
    const PLINT corner = chart.legend_right ? PL_POSITION_RIGHT : PL_POSITION_LEFT;
    pllegend(&lw, &lh, PL_LEGEND_BACKGROUND | PL_LEGEND_BOUNDING_BOX,
             PL_POSITION_TOP | corner | PL_POSITION_INSIDE, 0.02, 0.02, 0.1, 0, 15, 1, 0, 0, n,
             opt.data(), 1.0, 1.0, 2.0, 0.0,
             text_colours.data(), texts.data(), box_colours.data(), patterns.data(),
             box_scales.data(), box_widths.data(), colours.data(), styles.data(), widths.data(),
             symbols_colours.data(), scales.data(), numbers.data(), symbols.data());
  }
  return png.End();
}

absl::StatusOr<std::string> RenderMap(const FieldMap& map) {
  if (absl::Status s = CheckSize(map.width_px, map.height_px); !s.ok()) return s;
  if (map.nx < 2 || map.ny < 2 || map.value.size() != static_cast<size_t>(map.nx) * map.ny) {
    return absl::InvalidArgumentError(absl::StrCat("map: needs nx, ny >= 2 and nx * ny values, got ",
                                                   map.nx, " x ", map.ny, " and ", map.value.size()));
  }
  if (!(map.x_max > map.x_min) || !(map.y_max > map.y_min)) {
    return absl::InvalidArgumentError("map: needs x_max > x_min and y_max > y_min");
  }
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (double v : map.value)
    if (std::isfinite(v)) lo = std::min(lo, v), hi = std::max(hi, v);
  if (!std::isfinite(lo)) return absl::InvalidArgumentError("map: no finite value");
  if (map.two_colour) lo = 0, hi = 1;
  if (hi <= lo) hi = lo + (lo == 0 ? 1.0 : std::abs(lo) * 1e-6);
  // plimage takes idata[i][j] with i along x, and fills the cell from
  // sample i to sample i + 1 with sample i's value: one padded column and
  // row, over the cell edges, put every node at the centre of its cell.
  const int px = map.nx + 1, py = map.ny + 1;
  std::vector<PLFLT> storage(static_cast<size_t>(px) * py);
  std::vector<PLFLT*> rows(px);
  for (int i = 0; i < px; ++i) {
    rows[i] = storage.data() + static_cast<size_t>(i) * py;
    for (int j = 0; j < py; ++j) {
      const int si = std::min(i, map.nx - 1), sj = std::min(j, map.ny - 1);
      const double v = map.value[static_cast<size_t>(sj) * map.nx + si];
      rows[i][j] = std::isfinite(v) ? v : lo;
    }
  }
  // Pixel edges half an element outside the node centres.
  const double dx = (map.x_max - map.x_min) / (map.nx - 1), dy = (map.y_max - map.y_min) / (map.ny - 1);
  const double ex0 = map.x_min - 0.5 * dx, ex1 = map.x_max + 0.5 * dx;
  const double ey0 = map.y_min - 0.5 * dy, ey1 = map.y_max + 0.5 * dy;

  PngStream png(map.width_px, map.height_px);
  if (map.two_colour) {
    // Bonded: light grey; debonded: dark red.
    PLFLT pos[] = {0.0, 0.5, 0.5, 1.0};
    PLFLT r[] = {0.88, 0.88, 0.70, 0.70}, g[] = {0.88, 0.88, 0.05, 0.05}, b[] = {0.88, 0.88, 0.05, 0.05};
    plscmap1l(1, 4, pos, r, g, b, nullptr);
  } else {
    // Blue (low) - white - red (high) is misleading for one-signed fields:
    // a sequential dark-blue -> yellow ramp instead.
    PLFLT pos[] = {0.0, 0.35, 0.7, 1.0};
    PLFLT r[] = {0.05, 0.15, 0.85, 1.0}, g[] = {0.05, 0.45, 0.55, 0.95}, b[] = {0.35, 0.75, 0.25, 0.3};
    plscmap1l(1, 4, pos, r, g, b, nullptr);
  }
  pladv(0);
  plvpas(0.10, 0.82, 0.10, 0.90, (ey1 - ey0) / (ex1 - ex0));
  plwind(ex0, ex1, ey0, ey1);
  // plimagefr, not plimage: plimage rescales the colours to the data range
  // (an all-bonded map would come out all "debonded").
  plimagefr(rows.data(), px, py, ex0, ex1, ey0, ey1, lo, hi, lo, hi, nullptr, nullptr);
  plcol0(15);
  plbox("bcnst", 0.0, 0, "bcnstv", 0.0, 0);
  pllab(map.x_label.c_str(), map.y_label.c_str(), map.title.c_str());
  // Colour bar on the right.
  PLFLT cw, ch;
  const char* labels[] = {map.value_label.c_str()};
  PLINT label_opts[] = {PL_COLORBAR_LABEL_RIGHT};
  const char* axis_opts[] = {map.two_colour ? "bcv" : "bcvtm"};
  PLFLT ticks[] = {0.0};
  PLINT sub_ticks[] = {0};
  PLINT n_values[] = {2};
  PLFLT values[] = {lo, hi};
  PLFLT* value_arrays[] = {values};
  plcolorbar(&cw, &ch, PL_COLORBAR_GRADIENT, PL_POSITION_RIGHT | PL_POSITION_OUTSIDE, 0.03, 0.0,
             0.04, 0.8, 0, 15, 1, 0, 0, 0, 0, 1, label_opts, labels, 1, axis_opts, ticks, sub_ticks,
             n_values, value_arrays);
  return png.End();
}

}  // namespace laminate::plots
