// Ids for jobs and studies: "<prefix><16 hex digits>", unique per generator
// (splitmix64 over a counter seeded from the OS's entropy and the clock),
// unpredictable enough that an id does not reveal how many came before.
#ifndef LAMINATE_SERVER_COMMON_ID_GENERATOR_H_
#define LAMINATE_SERVER_COMMON_ID_GENERATOR_H_

#include <chrono>
#include <cstdint>
#include <mutex>
#include <random>
#include <string>

#include "absl/base/thread_annotations.h"
#include "absl/strings/str_format.h"
#include "absl/strings/string_view.h"

namespace laminate::server {

class IdGenerator {
 public:
  IdGenerator() {
    std::random_device rd;
    state_ = (static_cast<uint64_t>(rd()) << 32) ^ rd() ^
             static_cast<uint64_t>(std::chrono::system_clock::now().time_since_epoch().count());
  }

  std::string Next(absl::string_view prefix) {
    std::lock_guard<std::mutex> lock(mu_);
    state_ += 0x9e3779b97f4a7c15ULL;
    uint64_t z = state_;
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    z ^= z >> 31;
    return absl::StrFormat("%s%016x", prefix, z);
  }

 private:
  std::mutex mu_;
  uint64_t state_ ABSL_GUARDED_BY(mu_);
};

}  // namespace laminate::server

#endif  // LAMINATE_SERVER_COMMON_ID_GENERATOR_H_
