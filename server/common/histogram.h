// A fixed-bucket histogram in Prometheus form (cumulative buckets, sum, count).
// Thread-safe; cheap enough to record on every store write.
#ifndef LAMINATE_SERVER_COMMON_HISTOGRAM_H_
#define LAMINATE_SERVER_COMMON_HISTOGRAM_H_

#include <cstdint>
#include <mutex>
#include <string>
#include <vector>

namespace laminate::server {

class Histogram {
 public:
  // Upper bounds, increasing; +Inf is implied.
  explicit Histogram(std::vector<double> bounds)
      : bounds_(std::move(bounds)), counts_(bounds_.size() + 1, 0) {}
  void Record(double v) {
    std::lock_guard<std::mutex> lock(mu_);
    size_t i = 0;
    while (i < bounds_.size() && v > bounds_[i]) ++i;
    ++counts_[i];
    sum_ += v;
    ++count_;
  }
  // Appends "# TYPE" and the series lines for metric `name`.
  void AppendPrometheus(const std::string& name, const std::string& help, std::string* out) const;

 private:
  mutable std::mutex mu_;
  std::vector<double> bounds_;
  std::vector<uint64_t> counts_;
  double sum_ = 0;
  uint64_t count_ = 0;
};

}  // namespace laminate::server

#endif  // LAMINATE_SERVER_COMMON_HISTOGRAM_H_
