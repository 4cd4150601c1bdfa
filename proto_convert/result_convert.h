// Solver results (solver/run_result.h) <-> laminate.v1 result messages. The
// server stores the protos and needs both directions; a round trip is exact.
#ifndef LAMINATE_PROTO_CONVERT_RESULT_CONVERT_H_
#define LAMINATE_PROTO_CONVERT_RESULT_CONVERT_H_

#include "absl/status/statusor.h"
#include "laminate/v1/result.pb.h"
#include "solver/run_result.h"

namespace laminate::convert {

v1::Outcome OutcomeToProto(solver::Outcome outcome);
// InvalidArgument for OUTCOME_UNSPECIFIED or an unknown value.
absl::StatusOr<solver::Outcome> OutcomeFromProto(v1::Outcome outcome);

v1::EnergyLedger LedgerToProto(const solver::EnergyLedger& ledger);
solver::EnergyLedger LedgerFromProto(const v1::EnergyLedger& ledger);

// Every field of the summary. solver_version and scene_hash are not part of
// solver::Summary: the caller fills them (SolverVersion(), SceneHash()).
v1::RunSummary SummaryToProto(const solver::Summary& summary);
// Drops solver_version and scene_hash. InvalidArgument for a bad outcome.
absl::StatusOr<solver::Summary> SummaryFromProto(const v1::RunSummary& summary);

v1::TimeSeries TimeSeriesToProto(const solver::TimeSeries& series);
// InvalidArgument when the values are not rows * columns.
absl::StatusOr<solver::TimeSeries> TimeSeriesFromProto(const v1::TimeSeries& series);

v1::Snapshot SnapshotToProto(const solver::Snapshot& snapshot);
// InvalidArgument when a ply's arrays are not nx * ny long (bonded may be
// empty) or a bonded value is not 0/1.
absl::StatusOr<solver::Snapshot> SnapshotFromProto(const v1::Snapshot& snapshot);

}  // namespace laminate::convert

#endif  // LAMINATE_PROTO_CONVERT_RESULT_CONVERT_H_
