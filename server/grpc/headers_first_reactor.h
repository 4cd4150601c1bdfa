// A server-streaming reactor that sends the response headers first and starts
// its work only once they are out: gRPC calls OnSendInitialMetadataDone after
// it has bound the reactor, so nothing the work starts (a write, a Finish)
// waits in gRPC's backlog to be replayed by gRPC's set-up thread (why that
// matters: server/common/tsan_handoff.h). The watch, series and study-watch
// reactors share this order.
#ifndef LAMINATE_SERVER_GRPC_HEADERS_FIRST_REACTOR_H_
#define LAMINATE_SERVER_GRPC_HEADERS_FIRST_REACTOR_H_

#include <grpcpp/support/server_callback.h>

#include "server/common/tsan_handoff.h"

namespace laminate::server {

template <class Message>
class HeadersFirstWriteReactor : public grpc::ServerWriteReactor<Message> {
 protected:
  // The last statement of the derived constructor, so that the HandOff
  // covers every member it set.
  void SendHeaders() {
    this->StartSendInitialMetadata();
    HandOff(this);
  }
  // On a gRPC thread, once the headers are out: start the work.
  virtual void Start() = 0;
  // The headers could not be sent (the call is gone): finish it, CANCELLED.
  virtual void HeadersFailed() = 0;

 private:
  void OnSendInitialMetadataDone(bool ok) final {
    TakeOver(this);
    if (ok) {
      Start();
    } else {
      HeadersFailed();
    }
  }
};

}  // namespace laminate::server

#endif  // LAMINATE_SERVER_GRPC_HEADERS_FIRST_REACTOR_H_
