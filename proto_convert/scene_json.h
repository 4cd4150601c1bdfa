// JSON text <-> Protobuf messages, with the standard Protobuf JSON mapping
// (https://protobuf.dev/programming-guides/proto3/#json). Scenes are written
// by people, so parsing is strict: an unknown field is an error that names
// it. Printing keeps the .proto field names (snake_case), as the scene files
// are written.
#ifndef LAMINATE_PROTO_CONVERT_SCENE_JSON_H_
#define LAMINATE_PROTO_CONVERT_SCENE_JSON_H_

#include <string>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "google/protobuf/message.h"
#include "laminate/v1/scene.pb.h"

namespace laminate::convert {

struct JsonPrintOptions {
  // Indented, one field a line; false gives a single line.
  bool pretty = true;
  // Print fields that hold their default (0, false, "", first enum value).
  // On by default: in a result a 0 is a reading, not "unset".
  bool always_print_primitive_fields = true;
};

// Parses `json` into `message` (cleared first). InvalidArgument on malformed
// JSON, an unknown field (named in the message), or a value of the wrong
// type. `what` names the text in the error ("scene JSON", a file name).
absl::Status ParseJson(absl::string_view json, google::protobuf::Message* message,
                       absl::string_view what = "JSON");

// A scene from JSON text. Only parses: validation is SceneFromProto's job.
absl::StatusOr<v1::Scene> SceneFromJson(absl::string_view json,
                                        absl::string_view what = "scene JSON");

// Any message as JSON with the .proto field names. Non-finite doubles are
// printed as the strings "NaN", "Infinity", "-Infinity" (the standard
// mapping). A trailing newline is added when `pretty`.
absl::StatusOr<std::string> MessageToJson(const google::protobuf::Message& message,
                                          const JsonPrintOptions& options = {});

}  // namespace laminate::convert

#endif  // LAMINATE_PROTO_CONVERT_SCENE_JSON_H_
