// The gRPC channel of laminatectl and laminate-worker: plaintext, or TLS
// when a CA file is given (with a client certificate for servers that ask
// for one), and the bearer token each call carries.
#ifndef LAMINATE_CLIENT_CHANNEL_H_
#define LAMINATE_CLIENT_CHANNEL_H_

#include <memory>
#include <string>

#include "absl/status/statusor.h"
#include "grpcpp/channel.h"
#include "grpcpp/support/channel_arguments.h"

namespace laminate::client {

struct ChannelOptions {
  // HOST:PORT of the server.
  std::string server = "127.0.0.1:50051";
  // PEM file of the CA that signed the server's certificate; empty: plaintext.
  std::string tls_ca_file;
  // Client certificate and key (PEM) for servers started with --tls-client-ca.
  std::string tls_cert_file;
  std::string tls_key_file;
  // Name to check the server's certificate against instead of the host part
  // of `server` (e.g. the certificate's DNS name when dialling an IP).
  std::string tls_server_name;
};

// InvalidArgument naming the flag when a file cannot be read.
absl::StatusOr<std::shared_ptr<grpc::Channel>> MakeChannel(const ChannelOptions& options,
                                                           grpc::ChannelArguments args);

// "Bearer <token>", or "" for no token.
std::string BearerAuthorization(const std::string& token);

}  // namespace laminate::client

#endif  // LAMINATE_CLIENT_CHANNEL_H_
