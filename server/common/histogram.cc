#include "server/common/histogram.h"

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"

namespace laminate::server {

void Histogram::AppendPrometheus(const std::string& name, const std::string& help,
                                 std::string* out) const {
  std::lock_guard<std::mutex> lock(mu_);
  absl::StrAppend(out, "# HELP ", name, " ", help, "\n# TYPE ", name, " histogram\n");
  uint64_t cumulative = 0;
  for (size_t i = 0; i < bounds_.size(); ++i) {
    cumulative += counts_[i];
    absl::StrAppend(out, name, "_bucket{le=\"", absl::StrFormat("%g", bounds_[i]), "\"} ",
                    cumulative, "\n");
  }
  cumulative += counts_.back();
  absl::StrAppend(out, name, "_bucket{le=\"+Inf\"} ", cumulative, "\n");
  absl::StrAppend(out, name, "_sum ", absl::StrFormat("%.9g", sum_), "\n");
  absl::StrAppend(out, name, "_count ", count_, "\n");
}

}  // namespace laminate::server
