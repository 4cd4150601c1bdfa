#include "server/executor/slurm_flags.h"

namespace laminate::server {

void AddSlurmFlags(CLI::App& app, SlurmFlags* f) {
  SlurmExecutorOptions& o = f->options;
  app.add_flag("--slurm", f->enabled,
               "also run jobs as Slurm batch jobs (sbatch), one per job; see --slurm-min-node-steps");
  app.add_option("--slurm-min-node-steps", f->min_node_steps,
                 "jobs of at least this many node-steps (nodes x steps) go to Slurm, smaller ones "
                 "to the local workers (0: all to Slurm)")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  app.add_option("--slurm-partition", o.partition, "sbatch --partition (default: the cluster's)");
  app.add_option("--slurm-account", o.account, "sbatch --account");
  app.add_option("--slurm-time", o.time_limit, "sbatch --time, e.g. 01:00:00");
  app.add_option("--slurm-cpus", o.cpus_per_job, "sbatch --cpus-per-task = the worker's --threads")
      ->capture_default_str()
      ->check(CLI::Range(1, 1024));
  app.add_option("--slurm-sbatch-arg", o.sbatch_args, "extra sbatch option, verbatim (repeatable)");
  app.add_option("--slurm-worker-arg", o.worker_args,
                 "extra argument for every Slurm worker, verbatim (repeatable)");
  app.add_option("--slurm-worker-path", o.worker_path,
                 "laminate-worker as the nodes see it (default: the local worker path)");
  app.add_option("--slurm-server-address", o.server_address,
                 "gRPC HOST:PORT the nodes dial (default: the --grpc address; a wildcard host "
                 "becomes this host's name)");
  app.add_option("--slurm-max-in-flight", o.max_in_flight,
                 "Slurm jobs submitted and not yet ended, at most (the rest wait in the store)")
      ->capture_default_str()
      ->check(CLI::Range(1, 100000));
  app.add_option("--slurm-poll-seconds", f->poll_seconds, "how often squeue is asked")
      ->capture_default_str()
      ->check(CLI::Range(0.05, 3600.0));
  app.add_option("--slurm-log-dir", o.log_dir,
                 "absolute directory on a shared file system for the jobs' output and working "
                 "directory (default: output to /dev/null, working directory /tmp)");
  app.add_option("--slurm-job-name", o.job_name_prefix, "Slurm job names are NAME-<job id>")
      ->capture_default_str();
  app.add_option("--slurm-bin-dir", o.bin_dir, "directory of sbatch, squeue, scancel (default: PATH)");
}

std::function<std::string(int64_t)> SlurmRouter(int64_t min_node_steps) {
  return [min_node_steps](int64_t node_steps) -> std::string {
    return node_steps >= min_node_steps ? SlurmExecutor::kName : "";
  };
}

}  // namespace laminate::server
