// Time series rows kept to a bounded count: rows are sampled every `stride`
// steps; when the buffer passes its capacity every other row is dropped and
// the stride doubles. Memory stays O(capacity) however long the run.
#ifndef LAMINATE_SOLVER_SERIES_RECORDER_H_
#define LAMINATE_SOLVER_SERIES_RECORDER_H_

#include <cstdint>
#include <string>
#include <vector>

#include "solver/run_result.h"

namespace laminate::solver::internal {

class SeriesRecorder {
 public:
  SeriesRecorder(std::vector<std::string> columns, int capacity, int64_t stride);
  int64_t stride() const { return stride_; }
  bool Due(int64_t step) const { return step % stride_ == 0; }
  void Add(const std::vector<double>& row);
  TimeSeries Finish() &&;

 private:
  TimeSeries series_;
  size_t capacity_;
  int64_t stride_;
};

}  // namespace laminate::solver::internal

#endif  // LAMINATE_SOLVER_SERIES_RECORDER_H_
