#include "proto_convert/scene_json.h"

#include "absl/strings/str_cat.h"
#include "absl/strings/strip.h"
#include "google/protobuf/util/json_util.h"

namespace laminate::convert {
namespace {

// Protobuf 3.21 words its errors "(plies[1]) kindd: Cannot find field." and
// "(controls.series_rows): invalid value -1 for type TYPE_UINT32"; rewrite
// them in the field-path form of the validation errors:
// "plies[1].kindd: unknown field", "controls.series_rows: invalid value ...".
// Anything else is passed on as it is.
std::string FieldPathForm(absl::string_view detail) {
  constexpr absl::string_view kUnknown = ": Cannot find field.";
  if (absl::ConsumePrefix(&detail, "(")) {
    const size_t close = detail.find(')');
    if (close != absl::string_view::npos) {
      const absl::string_view parent = detail.substr(0, close);
      absl::string_view rest = detail.substr(close + 1);
      if (absl::ConsumePrefix(&rest, ": ")) {
        return absl::StrCat(parent, ": ", rest);
      }
      if (absl::ConsumePrefix(&rest, " ") && absl::ConsumeSuffix(&rest, kUnknown)) {
        return absl::StrCat(parent, parent.empty() ? "" : ".", rest,
                            ": unknown field");
      }
    }
    return absl::StrCat("(", detail);
  }
  absl::string_view field = detail;
  if (absl::ConsumeSuffix(&field, kUnknown)) {
    return absl::StrCat(field, ": unknown field");
  }
  return std::string(detail);
}

}  // namespace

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
        FieldPathForm(absl::string_view(detail.data(), detail.size()))));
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
