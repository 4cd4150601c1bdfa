#include "server/studies/analysis/richardson.h"

#include <cmath>

#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"

namespace laminate::studies {

double ObservedOrder(double h1, double h2, double h3, double a1, double a2, double a3) {
  const double d12 = a1 - a2, d23 = a2 - a3;
  if (d12 == 0 || d23 == 0 || (d12 > 0) != (d23 > 0)) return NAN;
  const double target = d12 / d23;
  // g(p) = (h1^p - h2^p) / (h2^p - h3^p) increases with p, from
  // ln(h1/h2)/ln(h2/h3) at p -> 0.
  auto g = [&](double p) {
    return (std::pow(h1, p) - std::pow(h2, p)) / (std::pow(h2, p) - std::pow(h3, p));
  };
  double lo = 1e-6, hi = 30;
  if (target <= g(lo)) return 0;    // differences barely shrink (order ~ 0 or below)
  if (target >= g(hi)) return hi;
  for (int k = 0; k < 200; ++k) {
    const double mid = 0.5 * (lo + hi);
    (g(mid) < target ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

RichardsonResult Richardson(const std::vector<double>& h, const std::vector<double>& a) {
  RichardsonResult out;
  const size_t n = h.size();
  if (n < 3 || a.size() != n) {
    out.verdict = absl::StrFormat("needs at least 3 levels (%d given)", static_cast<int>(n));
    return out;
  }
  for (size_t i = 0; i + 1 < n; ++i) {
    if (!(h[i] > h[i + 1] && h[i + 1] > 0)) {
      out.verdict = "levels must be positive and strictly decreasing";
      return out;
    }
  }
  for (double v : a) {
    if (!std::isfinite(v)) {
      out.verdict = "does not converge: a level's quantity is not finite";
      return out;
    }
  }
  for (size_t i = 0; i + 2 < n; ++i) {
    out.triple_orders.push_back(ObservedOrder(h[i], h[i + 1], h[i + 2], a[i], a[i + 1], a[i + 2]));
  }
  std::vector<std::string> diffs;
  bool sign_change = false;
  for (size_t i = 0; i + 1 < n; ++i) {
    diffs.push_back(absl::StrFormat("%.6g", a[i + 1] - a[i]));
    if (i > 0 && ((a[i + 1] - a[i]) > 0) != ((a[i] - a[i - 1]) > 0)) sign_change = true;
  }
  const std::string numbers = absl::StrCat("successive differences ", absl::StrJoin(diffs, ", "));
  const double h1 = h[n - 3], h2 = h[n - 2], h3 = h[n - 1];
  const double a1 = a[n - 3], a2 = a[n - 2], a3 = a[n - 1];
  if (a1 == a2 && a2 == a3) {
    out.converges = true;
    out.limit = a3;
    out.order = INFINITY;
    out.estimated_error.assign(n, 0);
    for (size_t i = 0; i < n; ++i) out.estimated_error[i] = std::abs(a[i] - a3);
    out.verdict = "the three finest levels agree exactly";
    return out;
  }
  if (sign_change) {
    out.verdict = absl::StrCat("does not converge: non-monotone (", numbers, ")");
    return out;
  }
  const double p = ObservedOrder(h1, h2, h3, a1, a2, a3);
  out.order = p;
  if (!std::isfinite(p) || p < kMinOrder || p > kMaxOrder) {
    out.verdict = absl::StrFormat(
        "does not converge: observed order %.3g outside [%.1f, %.1f] (%s)", p, kMinOrder,
        kMaxOrder, numbers);
    return out;
  }
  const double c = (a2 - a3) / (std::pow(h2, p) - std::pow(h3, p));
  out.limit = a3 - c * std::pow(h3, p);
  out.converges = true;
  for (size_t i = 0; i < n; ++i) out.estimated_error.push_back(std::abs(a[i] - out.limit));
  out.verdict = absl::StrFormat("converges: observed order %.3f, Richardson limit %.8g (%s)", p,
                                out.limit, numbers);
  return out;
}

}  // namespace laminate::studies
