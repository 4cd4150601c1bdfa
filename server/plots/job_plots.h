// A job's figures from its stored protos: the snapshot maps of plots/
// (deflection, delaminated bonds). The only code that knows both the result
// protos and the plain figure data.
#ifndef LAMINATE_SERVER_PLOTS_JOB_PLOTS_H_
#define LAMINATE_SERVER_PLOTS_JOB_PLOTS_H_

#include <string>

#include "absl/status/statusor.h"
#include "laminate/v1/jobs.pb.h"
#include "laminate/v1/result.pb.h"

namespace laminate::server {

// PNG bytes of `request.kind()` for one snapshot. `symmetry` is the job's
// scene symmetry (the modelled part is mirrored to the full target).
absl::StatusOr<std::string> RenderSnapshotPlot(const v1::Snapshot& snapshot,
                                               const v1::GetPlotRequest& request,
                                               v1::Symmetry symmetry);

}  // namespace laminate::server

#endif  // LAMINATE_SERVER_PLOTS_JOB_PLOTS_H_
