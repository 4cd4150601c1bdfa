// A study's figures from its StudyJob proto: residual against impact velocity
// (velocity sweep or ballistic limit: the member runs, the published eq. (12)
// curve, the fitted Lambert-Jonas curve) and error against run time
// (convergence). Shared by the REST gateway and laminatectl, so both give
// the same bytes.
#ifndef LAMINATE_SERVER_PLOTS_STUDY_PLOTS_H_
#define LAMINATE_SERVER_PLOTS_STUDY_PLOTS_H_

#include <string>

#include "absl/status/statusor.h"
#include "laminate/v1/study.pb.h"

namespace laminate::server {

// kind: "residual" or "convergence"; width/height 0 mean 800 x 600.
absl::StatusOr<std::string> RenderStudyPlot(const v1::StudyJob& study, const std::string& kind,
                                            int width_px, int height_px);

}  // namespace laminate::server

#endif  // LAMINATE_SERVER_PLOTS_STUDY_PLOTS_H_
