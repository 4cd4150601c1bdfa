#include "server/rest/request_deadline.h"

#include <arpa/inet.h>
#include <dirent.h>
#include <netinet/in.h>
#include <sys/socket.h>

#include <cstdlib>
#include <vector>

#include "absl/strings/str_cat.h"
#include "absl/strings/string_view.h"
#include "absl/time/clock.h"

namespace laminate::server {
namespace {

// "addr:port" of a socket address, or "" when it is not IPv4/IPv6.
std::string Key(const sockaddr_storage& a) {
  char text[INET6_ADDRSTRLEN] = {};
  if (a.ss_family == AF_INET) {
    const auto* in = reinterpret_cast<const sockaddr_in*>(&a);
    inet_ntop(AF_INET, &in->sin_addr, text, sizeof(text));
    return absl::StrCat(text, ":", ntohs(in->sin_port));
  }
  if (a.ss_family == AF_INET6) {
    const auto* in6 = reinterpret_cast<const sockaddr_in6*>(&a);
    inet_ntop(AF_INET6, &in6->sin6_addr, text, sizeof(text));
    return absl::StrCat(text, ":", ntohs(in6->sin6_port));
  }
  return "";
}

int Port(const sockaddr_storage& a) {
  if (a.ss_family == AF_INET) return ntohs(reinterpret_cast<const sockaddr_in*>(&a)->sin_port);
  if (a.ss_family == AF_INET6) return ntohs(reinterpret_cast<const sockaddr_in6*>(&a)->sin6_port);
  return -1;
}

// httplib reports an IPv4 peer of a dual-stack socket as plain IPv4.
std::string Normal(std::string key) {
  constexpr absl::string_view kMapped = "::ffff:";
  if (absl::string_view(key).substr(0, kMapped.size()) == kMapped) key.erase(0, kMapped.size());
  return key;
}

}  // namespace

RequestDeadline::RequestDeadline(int port, absl::Duration deadline, absl::Duration tick)
    : port_(port), deadline_(deadline), tick_(tick), thread_([this] { Loop(); }) {}

RequestDeadline::~RequestDeadline() {
  {
    std::lock_guard<std::mutex> lock(mu_);
    stop_ = true;
  }
  cv_.notify_all();
  thread_.join();
}

void RequestDeadline::RequestArrived(const std::string& peer_addr, int peer_port) {
  std::lock_guard<std::mutex> lock(mu_);
  connections_[Normal(absl::StrCat(peer_addr, ":", peer_port))].waiting_since =
      absl::InfiniteFuture();
}

void RequestDeadline::ResponseSent(const std::string& peer_addr, int peer_port) {
  std::lock_guard<std::mutex> lock(mu_);
  connections_[Normal(absl::StrCat(peer_addr, ":", peer_port))].waiting_since = absl::Now();
}

void RequestDeadline::Loop() {
  std::unique_lock<std::mutex> lock(mu_);
  while (!stop_) {
    cv_.wait_for(lock, absl::ToChronoMilliseconds(tick_));
    if (stop_) break;
    lock.unlock();
    Scan();
    lock.lock();
  }
}

void RequestDeadline::Scan() {
  // The REST server's connections: connected sockets on our local port.
  struct Open {
    int fd;
    std::string peer;
  };
  std::vector<Open> open;
  if (DIR* dir = opendir("/proc/self/fd")) {
    while (dirent* entry = readdir(dir)) {
      char* end = nullptr;
      const long fd = std::strtol(entry->d_name, &end, 10);
      if (end == entry->d_name || *end != '\0' || fd == dirfd(dir)) continue;
      sockaddr_storage local{}, peer{};
      socklen_t local_len = sizeof(local), peer_len = sizeof(peer);
      if (getsockname(static_cast<int>(fd), reinterpret_cast<sockaddr*>(&local), &local_len) != 0 ||
          Port(local) != port_ ||
          getpeername(static_cast<int>(fd), reinterpret_cast<sockaddr*>(&peer), &peer_len) != 0) {
        continue;
      }
      open.push_back({static_cast<int>(fd), Normal(Key(peer))});
    }
    closedir(dir);
  }
  const absl::Time now = absl::Now();
  std::lock_guard<std::mutex> lock(mu_);
  for (auto& [key, c] : connections_) c.seen = false;
  for (const Open& o : open) {
    auto [it, fresh] = connections_.try_emplace(o.peer, Connection{now, true});
    Connection& c = it->second;
    c.seen = true;
    if (fresh || now - c.waiting_since <= deadline_) continue;
    // Still the same connection (the fd was not closed and reused since)?
    sockaddr_storage peer{};
    socklen_t peer_len = sizeof(peer);
    if (getpeername(o.fd, reinterpret_cast<sockaddr*>(&peer), &peer_len) == 0 &&
        Normal(Key(peer)) == o.peer) {
      shutdown(o.fd, SHUT_RDWR);
      c.waiting_since = absl::InfiniteFuture();  // cut once
      ++cut_;
    }
  }
  for (auto it = connections_.begin(); it != connections_.end();) {
    it = it->second.seen ? std::next(it) : connections_.erase(it);
  }
}

}  // namespace laminate::server
