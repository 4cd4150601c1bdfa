#include "client/channel.h"

#include <cstdio>

#include "absl/strings/str_cat.h"
#include "grpcpp/create_channel.h"
#include "grpcpp/security/credentials.h"

namespace laminate::client {
namespace {

absl::Status ReadPem(const std::string& path, const char* flag, std::string* out) {
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (f == nullptr) {
    return absl::InvalidArgumentError(absl::StrCat(flag, ": cannot read ", path));
  }
  char buffer[4096];
  size_t n;
  while ((n = std::fread(buffer, 1, sizeof(buffer), f)) > 0) out->append(buffer, n);
  std::fclose(f);
  return absl::OkStatus();
}

}  // namespace

absl::StatusOr<std::shared_ptr<grpc::Channel>> MakeChannel(const ChannelOptions& options,
                                                           grpc::ChannelArguments args) {
  if (options.tls_ca_file.empty()) {
    if (!options.tls_cert_file.empty() || !options.tls_key_file.empty()) {
      return absl::InvalidArgumentError("--tls-cert/--tls-key need --tls-ca");
    }
    return grpc::CreateCustomChannel(options.server, grpc::InsecureChannelCredentials(), args);
  }
  if (options.tls_cert_file.empty() != options.tls_key_file.empty()) {
    return absl::InvalidArgumentError("--tls-cert and --tls-key go together");
  }
  grpc::SslCredentialsOptions ssl;
  if (absl::Status s = ReadPem(options.tls_ca_file, "--tls-ca", &ssl.pem_root_certs); !s.ok()) {
    return s;
  }
  if (!options.tls_cert_file.empty()) {
    if (absl::Status s = ReadPem(options.tls_cert_file, "--tls-cert", &ssl.pem_cert_chain);
        !s.ok()) {
      return s;
    }
    if (absl::Status s = ReadPem(options.tls_key_file, "--tls-key", &ssl.pem_private_key);
        !s.ok()) {
      return s;
    }
  }
  if (!options.tls_server_name.empty()) {
    args.SetSslTargetNameOverride(options.tls_server_name);
  }
  return grpc::CreateCustomChannel(options.server, grpc::SslCredentials(ssl), args);
}

std::string BearerAuthorization(const std::string& token) {
  return token.empty() ? std::string() : absl::StrCat("Bearer ", token);
}

}  // namespace laminate::client
