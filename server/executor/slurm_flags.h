// laminate-server's --slurm-* flags: the Slurm executor's options and the
// size threshold that routes jobs to it (the rest run on local workers).
#ifndef LAMINATE_SERVER_EXECUTOR_SLURM_FLAGS_H_
#define LAMINATE_SERVER_EXECUTOR_SLURM_FLAGS_H_

#include <cstdint>
#include <string>

#include <CLI/CLI.hpp>

#include "server/executor/slurm_executor.h"

namespace laminate::server {

struct SlurmFlags {
  bool enabled = false;
  // Jobs of at least this many node-steps (estimated nodes x steps) go to
  // Slurm; smaller ones to the local workers. 0: every job.
  int64_t min_node_steps = 0;
  double poll_seconds = 2;
  SlurmExecutorOptions options;
};

void AddSlurmFlags(CLI::App& app, SlurmFlags* flags);

// The router JobManager uses: "slurm" at or above the threshold, "" below.
std::function<std::string(int64_t)> SlurmRouter(int64_t min_node_steps);

}  // namespace laminate::server

#endif  // LAMINATE_SERVER_EXECUTOR_SLURM_FLAGS_H_
