// A deadline for a request to arrive on the REST server's connections
// (slow-loris: a client that trickles its request line and headers one byte
// at a time never trips httplib's per-read timeout and holds one of its
// threads for as long as it likes).
//
// cpp-httplib 0.11 gives no hook between accept() and the parsed request, so
// a watchdog thread looks at the process's open sockets once per `tick`:
// every connected socket whose local port is the REST port is one of its
// connections. A connection that has waited longer than `deadline` for a
// whole request (since it was first seen, or since its last response) is
// shut down, which ends httplib's blocked read at once. The gateway tells
// the guard when a request's line and headers have arrived (RequestArrived,
// from httplib's pre-routing handler) and when its response is written
// (ResponseSent, from the logger); connections are told apart by the peer's
// address and port. A body is not covered (httplib's per-read timeout and
// the body size limit are what bound it).
#ifndef LAMINATE_SERVER_REST_REQUEST_DEADLINE_H_
#define LAMINATE_SERVER_REST_REQUEST_DEADLINE_H_

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <map>
#include <mutex>
#include <string>
#include <thread>

#include "absl/time/time.h"

namespace laminate::server {

class RequestDeadline {
 public:
  RequestDeadline(int port, absl::Duration deadline, absl::Duration tick = absl::Milliseconds(500));
  ~RequestDeadline();
  RequestDeadline(const RequestDeadline&) = delete;
  RequestDeadline& operator=(const RequestDeadline&) = delete;

  void RequestArrived(const std::string& peer_addr, int peer_port);
  void ResponseSent(const std::string& peer_addr, int peer_port);
  // Connections cut so far.
  uint64_t cut() const { return cut_.load(); }

 private:
  struct Connection {
    absl::Time waiting_since;  // for a request; InfiniteFuture while one is served
    bool seen = true;          // in the last scan
  };
  void Loop();
  void Scan();

  const int port_;
  const absl::Duration deadline_, tick_;
  std::mutex mu_;
  std::condition_variable cv_;
  bool stop_ = false;                              // guarded by mu_
  std::map<std::string, Connection> connections_;  // "addr:port" -> state, guarded by mu_
  std::atomic<uint64_t> cut_{0};
  std::thread thread_;
};

}  // namespace laminate::server

#endif  // LAMINATE_SERVER_REST_REQUEST_DEADLINE_H_
