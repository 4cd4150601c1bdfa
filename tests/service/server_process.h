// A laminate-server child process for tests: started on loopback with
// port 0, its bound addresses read from its stdout, its log in a file.
#ifndef LAMINATE_TESTS_SERVICE_SERVER_PROCESS_H_
#define LAMINATE_TESTS_SERVICE_SERVER_PROCESS_H_

#include <sys/types.h>

#include <string>
#include <vector>

namespace laminate::testing {

class ServerProcess {
 public:
  ServerProcess(std::string db_path, std::string log_path, std::vector<std::string> extra_args)
      : db_path_(std::move(db_path)), log_path_(std::move(log_path)),
        extra_args_(std::move(extra_args)) {}
  ~ServerProcess();
  // Starts it and waits (up to 20 s) for both "listening on" lines.
  bool Start();
  void Kill9();
  // SIGTERM and wait; returns the exit code (or -signal).
  int Terminate(int timeout_s = 30);
  pid_t pid() const { return pid_; }
  const std::string& grpc_address() const { return grpc_address_; }
  int http_port() const { return http_port_; }

 private:
  std::string db_path_, log_path_;
  std::vector<std::string> extra_args_;
  pid_t pid_ = -1;
  std::string grpc_address_;
  int http_port_ = 0;
};

// GET http://127.0.0.1:port/path; the whole response (status line, headers,
// body), empty on a connection error.
std::string HttpGet(int port, const std::string& path);

// "ok" or what PRAGMA integrity_check says.
std::string IntegrityCheck(const std::string& db_path);

// A fresh directory under /tmp, removed by the destructor.
class TempDir {
 public:
  TempDir();
  ~TempDir();
  const std::string& path() const { return path_; }

 private:
  std::string path_;
};

}  // namespace laminate::testing

#endif  // LAMINATE_TESTS_SERVICE_SERVER_PROCESS_H_
