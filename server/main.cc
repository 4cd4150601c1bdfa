// laminate-server: the job server. Serves JobService (public) and
// WorkerService (internal) over gRPC, the REST/JSON mirror and /metrics over
// HTTP, keeps everything in one SQLite file, and runs jobs in a pool of local
// laminate-worker processes (never in this process).
//
//   laminate-server --db ./laminate.db --grpc 127.0.0.1:50051 --http 127.0.0.1:8080 --workers N
#include <fcntl.h>
#include <signal.h>
#include <sys/file.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>
#include <thread>

#include <grpcpp/ext/proto_server_reflection_plugin.h>
#include <grpcpp/grpcpp.h>
#include <grpcpp/health_check_service_interface.h>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_split.h"
#include "server/common/thread_pool.h"
#include "server/core/job_manager.h"
#include "server/executor/local_process_executor.h"
#include "server/grpc/job_service.h"
#include "server/grpc/worker_service.h"
#include "server/store/store.h"
#include "solver/scene_estimate.h"
#include "spdlog/sinks/stdout_sinks.h"
#include "spdlog/spdlog.h"

#if defined(LAMINATE_HAVE_REST)
#include "server/rest/rest_gateway.h"
#else
#include <httplib.h>
#endif

namespace {

using laminate::server::Store;

struct Flags {
  std::string db = "laminate.db";
  std::string grpc = "127.0.0.1:50051";
  std::string http = "127.0.0.1:8080";
  int workers = -1;  // -1: cores
  int worker_threads = 1;
  std::string worker_path;
  std::vector<std::string> worker_args;
  double lease_seconds = 30;
  int max_attempts = 3;
  double grace_seconds = 30;
  int watch_buffer = 1024;
  int64_t watch_max_lag = 10000;
  bool db_sync_normal = false;
  int64_t db_max_pages = 0;
  std::string log_level = "info";
};

// "HOST:PORT" -> (host, port); accepts [v6]:port.
bool SplitHostPort(const std::string& addr, std::string* host, int* port) {
  size_t colon = addr.rfind(':');
  if (colon == std::string::npos) return false;
  *host = addr.substr(0, colon);
  if (host->size() >= 2 && host->front() == '[' && host->back() == ']') {
    *host = host->substr(1, host->size() - 2);
  }
  try {
    *port = std::stoi(addr.substr(colon + 1));
  } catch (...) {
    return false;
  }
  return *port >= 0 && *port < 65536;
}

std::string DefaultWorkerPath() {
  std::error_code ec;
  std::filesystem::path self = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (ec) return "laminate-worker";
  std::filesystem::path beside = self.parent_path() / "laminate-worker";
  if (std::filesystem::exists(beside)) return beside.string();
  std::filesystem::path built = self.parent_path().parent_path() / "worker" / "laminate-worker";
  if (std::filesystem::exists(built)) return built.string();
  return beside.string();
}

int Serve(const Flags& flags, sigset_t signals) {
  // One server per database file: a second one would be a second writer.
  const std::string lock_path = flags.db + ".lock";
  int lock_fd = open(lock_path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (lock_fd < 0 || flock(lock_fd, LOCK_EX | LOCK_NB) != 0) {
    spdlog::critical("event=db_locked db={} lock={} error=\"another laminate-server uses this "
                     "database\"",
                     flags.db, lock_path);
    return 1;
  }
  laminate::server::StoreOptions store_options;
  store_options.path = flags.db;
  store_options.sync_full = !flags.db_sync_normal;
  store_options.max_page_count = flags.db_max_pages;
  auto store = Store::Open(store_options);
  if (!store.ok()) {
    spdlog::critical("event=store_open_failed db={} error=\"{}\"", flags.db,
                     store.status().ToString());
    return 1;
  }
  spdlog::info("event=store_open db={} schema_version={}", flags.db, (*store)->schema_version());

  laminate::server::JobManagerOptions job_options;
  job_options.lease = absl::Milliseconds(static_cast<int64_t>(flags.lease_seconds * 1000));
  job_options.max_attempts = flags.max_attempts;
  job_options.watcher_buffer = static_cast<size_t>(std::max(1, flags.watch_buffer));
  job_options.watcher_max_lag = flags.watch_max_lag;
  job_options.solver_version = laminate::solver::SolverVersion();
  laminate::server::JobManager manager(store->get(), job_options);
  manager.Start();

  const unsigned cores = std::max(1u, std::thread::hardware_concurrency());
  laminate::server::ThreadPool pool(static_cast<int>(std::max(4u, 2 * cores)));
  laminate::server::JobServiceImpl job_service(&manager, &pool);
  laminate::server::WorkerServiceImpl worker_service(&manager, &pool);

  grpc::EnableDefaultHealthCheckService(true);
  grpc::reflection::InitProtoReflectionServerBuilderPlugin();
  grpc::ServerBuilder builder;
  int grpc_port = 0;
  builder.AddListeningPort(flags.grpc, grpc::InsecureServerCredentials(), &grpc_port);
  builder.RegisterService(&job_service);
  builder.RegisterService(&worker_service);
  builder.SetMaxReceiveMessageSize(64 << 20);
  std::unique_ptr<grpc::Server> server = builder.BuildAndStart();
  if (!server || grpc_port == 0) {
    spdlog::critical("event=grpc_bind_failed address={}", flags.grpc);
    return 1;
  }
  std::string grpc_host;
  int ignored = 0;
  SplitHostPort(flags.grpc, &grpc_host, &ignored);
  std::printf("grpc listening on %s:%d\n", grpc_host.c_str(), grpc_port);
  std::fflush(stdout);

  std::string http_host;
  int http_port = 0;
  if (!SplitHostPort(flags.http, &http_host, &http_port)) {
    spdlog::critical("event=bad_flag flag=--http value={}", flags.http);
    return 1;
  }
  std::unique_ptr<laminate::server::LocalProcessExecutor> executor;
  auto metrics = [&manager, &executor] {
    std::string text = manager.MetricsText();
    absl::StrAppend(&text,
                    "# HELP laminate_local_workers Local worker processes alive.\n"
                    "# TYPE laminate_local_workers gauge\nlaminate_local_workers ",
                    executor ? executor->live_workers() : 0, "\n");
    return text;
  };
#if defined(LAMINATE_HAVE_REST)
  laminate::server::RestOptions rest_options;
  rest_options.host = http_host;
  rest_options.port = http_port;
  rest_options.metrics_text = metrics;
  auto gateway =
      laminate::server::RestGateway::Start(server->InProcessChannel(grpc::ChannelArguments()),
                                           rest_options);
  if (!gateway.ok()) {
    spdlog::critical("event=http_start_failed address={} error=\"{}\"", flags.http,
                     gateway.status().ToString());
    return 1;
  }
  std::printf("http listening on %s:%d\n", http_host.c_str(), (*gateway)->port());
#else
  // Without the REST mirror: /metrics and /healthz only.
  httplib::Server http;
  http.Get("/metrics", [&](const httplib::Request&, httplib::Response& res) {
    res.set_content(metrics(), "text/plain; version=0.0.4");
  });
  http.Get("/healthz", [](const httplib::Request&, httplib::Response& res) {
    res.set_content("ok\n", "text/plain");
  });
  int bound = http_port == 0 ? http.bind_to_any_port(http_host.c_str())
                             : (http.bind_to_port(http_host.c_str(), http_port) ? http_port : -1);
  if (bound < 0) {
    spdlog::critical("event=http_bind_failed address={}", flags.http);
    return 1;
  }
  std::thread http_thread([&] { http.listen_after_bind(); });
  std::printf("http listening on %s:%d\n", http_host.c_str(), bound);
#endif
  std::fflush(stdout);

  const int workers = flags.workers < 0 ? static_cast<int>(cores) : flags.workers;
  if (workers > 0) {
    laminate::server::LocalProcessExecutorOptions exec_options;
    exec_options.worker_path = flags.worker_path.empty() ? DefaultWorkerPath() : flags.worker_path;
    exec_options.workers = workers;
    exec_options.threads_per_worker = flags.worker_threads;
    exec_options.extra_args = flags.worker_args;
    executor = std::make_unique<laminate::server::LocalProcessExecutor>(exec_options);
    // Local workers reach us on loopback whatever interface we listen on.
    std::string local = (grpc_host == "0.0.0.0" || grpc_host == "::" || grpc_host.empty())
                            ? "127.0.0.1"
                            : grpc_host;
    if (local.find(':') != std::string::npos) local = absl::StrCat("[", local, "]");
    absl::Status s = executor->Start(absl::StrCat(local, ":", grpc_port));
    if (!s.ok()) {
      spdlog::critical("event=executor_start_failed error=\"{}\"", s.ToString());
      return 1;
    }
  }
  spdlog::info("event=server_ready grpc_port={} workers={} lease_s={} db={}", grpc_port, workers,
               flags.lease_seconds, flags.db);

  int sig = 0;
  sigwait(&signals, &sig);
  spdlog::info("event=drain_begin signal={} grace_s={}", sig, flags.grace_seconds);
  manager.BeginDrain();
  if (auto* health = server->GetHealthCheckService()) health->SetServingStatus(false);
  bool idle = manager.WaitForRunning(absl::Milliseconds(static_cast<int64_t>(flags.grace_seconds * 1000)));
  if (!idle) {
    absl::Status s = manager.RequeueRunning("server shut down before the run finished; queued again");
    spdlog::warn("event=drain_requeued status=\"{}\"", s.ToString());
  }
  if (executor) executor->Stop(absl::Seconds(3));
  spdlog::info("event=drain_workers_stopped");
#if defined(LAMINATE_HAVE_REST)
  (*gateway)->Stop();
#else
  http.stop();
  http_thread.join();
#endif
  spdlog::info("event=drain_http_stopped");
  server->Shutdown(std::chrono::system_clock::now() + std::chrono::seconds(2));
  spdlog::info("event=drain_grpc_stopped");
  manager.Stop();
  (*store)->Close();
  spdlog::info("event=server_stopped");
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"laminate-server: queues, runs and stores laminate simulation jobs"};
  Flags flags;
  app.add_option("--db", flags.db, "SQLite database file (created when missing)")
      ->capture_default_str();
  app.add_option("--grpc", flags.grpc, "gRPC address HOST:PORT (port 0 picks a free one)")
      ->capture_default_str();
  app.add_option("--http", flags.http, "REST/metrics address HOST:PORT (port 0 picks a free one)")
      ->capture_default_str();
  app.add_option("--workers", flags.workers, "local worker processes (default: cores; 0: none)");
  app.add_option("--worker-threads", flags.worker_threads, "solver threads per worker")
      ->capture_default_str();
  app.add_option("--worker-path", flags.worker_path,
                 "laminate-worker binary (default: beside this binary)");
  app.add_option("--worker-arg", flags.worker_args, "extra argument for every local worker");
  app.add_option("--lease-seconds", flags.lease_seconds, "job lease length")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  app.add_option("--max-attempts", flags.max_attempts,
                 "leases a job may get before it FAILS (INFRASTRUCTURE)")
      ->capture_default_str()
      ->check(CLI::Range(1, 100));
  app.add_option("--grace-seconds", flags.grace_seconds,
                 "on SIGTERM, how long running jobs may finish before they are queued again")
      ->capture_default_str();
  app.add_option("--watch-buffer", flags.watch_buffer, "live events buffered per watcher")
      ->capture_default_str();
  app.add_option("--watch-max-lag", flags.watch_max_lag,
                 "a watcher further behind than this many events is told it overflowed")
      ->capture_default_str();
  app.add_flag("--db-sync-normal", flags.db_sync_normal,
               "PRAGMA synchronous=NORMAL (survives a crash, not a power loss)");
  // Tests only (hidden): caps the database at N pages, a full disk on demand.
  app.add_option("--db-max-pages", flags.db_max_pages, "")->group("");
  app.add_option("--log-level", flags.log_level, "trace, debug, info, warn, error")
      ->capture_default_str();
  CLI11_PARSE(app, argc, argv);

  auto logger = spdlog::stderr_logger_mt("server");
  spdlog::set_default_logger(logger);
  spdlog::set_pattern("%Y-%m-%dT%H:%M:%S.%fZ level=%l proc=server %v",
                      spdlog::pattern_time_type::utc);
  spdlog::set_level(spdlog::level::from_str(flags.log_level));

  // SIGTERM/SIGINT are taken by sigwait; every thread inherits the mask.
  sigset_t signals;
  sigemptyset(&signals);
  sigaddset(&signals, SIGTERM);
  sigaddset(&signals, SIGINT);
  pthread_sigmask(SIG_BLOCK, &signals, nullptr);
  signal(SIGPIPE, SIG_IGN);
  return Serve(flags, signals);
}
