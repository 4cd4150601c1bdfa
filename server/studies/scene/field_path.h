// Numeric scene fields addressed by path, e.g. "materials[0].strength_pa",
// "projectile.velocity_m_s", "controls.snapshot_times_s[2]": read and set
// through Protobuf reflection, so any numeric field of the Scene (or any
// other message) is reachable without a list to maintain. Errors name the
// path, the segment that failed and why.
#ifndef LAMINATE_SERVER_STUDIES_SCENE_FIELD_PATH_H_
#define LAMINATE_SERVER_STUDIES_SCENE_FIELD_PATH_H_

#include <string>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "google/protobuf/message.h"

namespace laminate::studies {

// The value of the numeric field at `path` (unset fields read as their
// default). InvalidArgument for a bad path, an index out of range or a
// field that is not numeric.
absl::StatusOr<double> GetNumericField(const google::protobuf::Message& message,
                                       const std::string& path);

// Sets it (integer fields need an integral value in range). Indices must
// address existing elements: a path never grows a repeated field.
absl::Status SetNumericField(google::protobuf::Message* message, const std::string& path,
                             double value);

}  // namespace laminate::studies

#endif  // LAMINATE_SERVER_STUDIES_SCENE_FIELD_PATH_H_
