// google.rpc.Status with a google.rpc.RetryInfo detail, serialised for
// grpc::Status's error_details (sent as grpc-status-details-bin), written
// with the wire format by hand: Debian ships no googleapis C++ protos, and
// two small messages do not justify vendoring them.
//   google.rpc.Status    { int32 code = 1; string message = 2; repeated Any details = 3; }
//   google.rpc.RetryInfo { google.protobuf.Duration retry_delay = 1; }
#ifndef LAMINATE_SERVER_GRPC_RETRY_DETAILS_H_
#define LAMINATE_SERVER_GRPC_RETRY_DETAILS_H_

#include <string>

#include "absl/strings/string_view.h"
#include "absl/time/time.h"
#include "google/protobuf/any.pb.h"
#include "google/protobuf/duration.pb.h"
#include "google/protobuf/io/coded_stream.h"
#include "google/protobuf/io/zero_copy_stream_impl_lite.h"

namespace laminate::server {

inline constexpr char kRetryInfoTypeUrl[] = "type.googleapis.com/google.rpc.RetryInfo";

inline std::string RetryInfoStatusDetails(int code, absl::string_view message,
                                          absl::Duration delay) {
  using google::protobuf::io::CodedOutputStream;
  using google::protobuf::io::StringOutputStream;
  auto length_delimited = [](CodedOutputStream* out, int field, const std::string& bytes) {
    out->WriteTag(static_cast<uint32_t>(field) << 3 | 2);
    out->WriteVarint32(static_cast<uint32_t>(bytes.size()));
    out->WriteString(bytes);
  };
  google::protobuf::Duration d;
  const int64_t ns = absl::ToInt64Nanoseconds(delay);
  d.set_seconds(ns / 1000000000);
  d.set_nanos(static_cast<int32_t>(ns % 1000000000));
  std::string retry_info;
  {
    StringOutputStream sink(&retry_info);
    CodedOutputStream out(&sink);
    length_delimited(&out, 1, d.SerializeAsString());
  }
  google::protobuf::Any any;
  any.set_type_url(kRetryInfoTypeUrl);
  any.set_value(retry_info);
  std::string status;
  {
    StringOutputStream sink(&status);
    CodedOutputStream out(&sink);
    out.WriteTag(1 << 3 | 0);
    out.WriteVarint32SignExtended(code);
    length_delimited(&out, 2, std::string(message));
    length_delimited(&out, 3, any.SerializeAsString());
  }
  return status;
}

}  // namespace laminate::server

#endif  // LAMINATE_SERVER_GRPC_RETRY_DETAILS_H_
