// Runs an external program (sbatch, squeue, scancel, ...) without a shell:
// argv as given, stdout and stderr captured, killed when it overruns its
// time limit. Used by the cluster executors.
#ifndef LAMINATE_SERVER_EXECUTOR_COMMAND_H_
#define LAMINATE_SERVER_EXECUTOR_COMMAND_H_

#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "absl/time/time.h"

namespace laminate::server {

struct CommandResult {
  // Exit status; 128 + N when killed by signal N.
  int exit_code = 0;
  std::string out;
  std::string err;
};

// Error (Unavailable) only when the program could not be started or ran
// past `timeout`; a non-zero exit is a result. `extra_env` ("NAME=value")
// is added to (or replaces in) this process's environment for the child
// only: how secrets reach a program without its command line.
absl::StatusOr<CommandResult> RunCommand(const std::vector<std::string>& argv,
                                         absl::Duration timeout,
                                         const std::vector<std::string>& extra_env = {});

}  // namespace laminate::server

#endif  // LAMINATE_SERVER_EXECUTOR_COMMAND_H_
