#include "solver/run_result.h"

#include <cmath>

namespace laminate::solver {

const char* OutcomeName(Outcome o) {
  switch (o) {
    case Outcome::kPerforated: return "PERFORATED";
    case Outcome::kDefeated: return "DEFEATED";
    case Outcome::kTimeLimit: return "TIME_LIMIT";
    case Outcome::kUnstable: return "UNSTABLE";
    case Outcome::kCancelled: return "CANCELLED";
  }
  return "OUTCOME_UNSPECIFIED";
}

double EnergyLedger::RelativeResidual() const {
  const double in = EnergyIn();
  return in > 0 ? std::abs(residual_j) / in : 0.0;
}

int TimeSeries::Column(const std::string& name) const {
  for (size_t i = 0; i < columns.size(); ++i)
    if (columns[i] == name) return static_cast<int>(i);
  return -1;
}

}  // namespace laminate::solver
