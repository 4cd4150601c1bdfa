#include "solver/series_recorder.h"

#include <algorithm>

namespace laminate::solver::internal {

SeriesRecorder::SeriesRecorder(std::vector<std::string> columns, int capacity, int64_t stride)
    : capacity_(std::max(2, capacity)), stride_(std::max<int64_t>(1, stride)) {
  series_.columns = std::move(columns);
}

void SeriesRecorder::Add(const std::vector<double>& row) {
  series_.values.insert(series_.values.end(), row.begin(), row.end());
  const size_t cols = series_.columns.size();
  if (series_.rows() > capacity_) {
    // Keep rows 0, 2, 4, ...: the kept rows stay on the doubled stride.
    size_t kept = 0;
    for (size_t r = 0; r < series_.rows(); r += 2, ++kept)
      std::copy_n(series_.values.begin() + r * cols, cols, series_.values.begin() + kept * cols);
    series_.values.resize(kept * cols);
    stride_ *= 2;
  }
}

TimeSeries SeriesRecorder::Finish() && { return std::move(series_); }

}  // namespace laminate::solver::internal
