// Where workers come from. The server never runs solver code itself: an
// Executor provides laminate-worker processes that lease jobs over the
// WorkerService. LocalProcessExecutor spawns them on this machine; a cluster
// executor (Slurm) can submit them as batch jobs behind the same interface.
//
// Ownership: the server owns the Executor; Start() before serving jobs,
// Stop() before the gRPC server shuts down. Stop() is idempotent.
#ifndef LAMINATE_SERVER_EXECUTOR_EXECUTOR_H_
#define LAMINATE_SERVER_EXECUTOR_EXECUTOR_H_

#include <string>

#include "absl/status/status.h"
#include "absl/time/time.h"

namespace laminate::server {

class Executor {
 public:
  virtual ~Executor() = default;
  // Begins providing workers that connect to `server_address`.
  virtual absl::Status Start(const std::string& server_address) = 0;
  // Stops the workers: asks them to exit, waits up to `grace`, then kills.
  virtual void Stop(absl::Duration grace) = 0;
  // Jobs this executor can run at once.
  virtual int capacity() const = 0;
  // Workers alive now.
  virtual int live_workers() const = 0;
  virtual std::string name() const = 0;
};

}  // namespace laminate::server

#endif  // LAMINATE_SERVER_EXECUTOR_EXECUTOR_H_
