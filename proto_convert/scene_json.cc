#include "proto_convert/scene_json.h"

#include "absl/strings/str_cat.h"
#include "google/protobuf/util/json_util.h"

namespace laminate::convert {

absl::Status ParseJson(absl::string_view json, google::protobuf::Message* message,
                       absl::string_view what) {
  message->Clear();
  google::protobuf::util::JsonParseOptions options;
  options.ignore_unknown_fields = false;
  options.case_insensitive_enum_parsing = false;
  const auto status = google::protobuf::util::JsonStringToMessage(
      google::protobuf::StringPiece(json.data(), json.size()), message, options);
  if (!status.ok()) {
    message->Clear();
    const auto detail = status.message();
    return absl::InvalidArgumentError(absl::StrCat(
        what, ": cannot parse as ", message->GetDescriptor()->full_name(), ": ",
        absl::string_view(detail.data(), detail.size())));
  }
  return absl::OkStatus();
}

absl::StatusOr<v1::Scene> SceneFromJson(absl::string_view json,
                                        absl::string_view what) {
  v1::Scene scene;
  if (absl::Status s = ParseJson(json, &scene, what); !s.ok()) return s;
  return scene;
}

absl::StatusOr<std::string> MessageToJson(const google::protobuf::Message& message,
                                          const JsonPrintOptions& options) {
  google::protobuf::util::JsonPrintOptions print;
  print.add_whitespace = options.pretty;
  print.always_print_primitive_fields = options.always_print_primitive_fields;
  print.always_print_enums_as_ints = false;
  print.preserve_proto_field_names = true;
  std::string out;
  const auto status =
      google::protobuf::util::MessageToJsonString(message, &out, print);
  if (!status.ok()) {
    const auto detail = status.message();
    return absl::InternalError(
        absl::StrCat("cannot print ", message.GetDescriptor()->full_name(),
                     " as JSON: ", absl::string_view(detail.data(), detail.size())));
  }
  if (options.pretty && (out.empty() || out.back() != '\n')) out.push_back('\n');
  return out;
}

}  // namespace laminate::convert
