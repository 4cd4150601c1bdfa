#include "server/core/progress_hub.h"

#include <algorithm>
#include <vector>

namespace laminate::server {

Subscription::Next Subscription::Pop(v1::JobEvent* event) {
  std::lock_guard<std::mutex> lock(mu_);
  if (overflowed_) return Next::kOverflow;
  if (!buffer_.empty()) {
    *event = std::move(buffer_.front());
    buffer_.pop_front();
    return Next::kEvent;
  }
  return closed_ ? Next::kClosed : Next::kEmpty;
}

void Subscription::ClearOverflow() {
  std::lock_guard<std::mutex> lock(mu_);
  overflowed_ = false;
}

int64_t Subscription::latest_sequence() {
  std::lock_guard<std::mutex> lock(mu_);
  return latest_seq_;
}

void Subscription::SetNotify(std::function<void()> notify) {
  std::lock_guard<std::mutex> lock(mu_);
  notify_ = std::move(notify);
}

void Subscription::Push(const v1::JobEvent& event) {
  std::function<void()> notify;
  {
    std::lock_guard<std::mutex> lock(mu_);
    if (closed_) return;
    latest_seq_ = std::max(latest_seq_, event.sequence());
    if (!overflowed_) {
      if (buffer_.size() >= capacity_) {
        overflowed_ = true;
        buffer_.clear();
      } else {
        buffer_.push_back(event);
      }
    }
    notify = notify_;
  }
  if (notify) notify();
}

void Subscription::Close() {
  std::function<void()> notify;
  {
    std::lock_guard<std::mutex> lock(mu_);
    closed_ = true;
    notify = notify_;
  }
  if (notify) notify();
}

std::shared_ptr<Subscription> ProgressHub::Subscribe(const std::string& job_id) {
  auto sub = std::make_shared<Subscription>(job_id, capacity_);
  std::lock_guard<std::mutex> lock(mu_);
  subs_[job_id].insert(sub);
  return sub;
}

void ProgressHub::Unsubscribe(const std::shared_ptr<Subscription>& sub) {
  std::lock_guard<std::mutex> lock(mu_);
  auto it = subs_.find(sub->job_id());
  if (it == subs_.end()) return;
  it->second.erase(sub);
  if (it->second.empty()) subs_.erase(it);
}

void ProgressHub::Publish(const v1::JobEvent& event) {
  std::vector<std::shared_ptr<Subscription>> targets;
  {
    std::lock_guard<std::mutex> lock(mu_);
    auto it = subs_.find(event.job_id());
    if (it == subs_.end()) return;
    targets.assign(it->second.begin(), it->second.end());
  }
  for (auto& sub : targets) sub->Push(event);
}

void ProgressHub::CloseJob(const std::string& job_id) {
  std::vector<std::shared_ptr<Subscription>> targets;
  {
    std::lock_guard<std::mutex> lock(mu_);
    auto it = subs_.find(job_id);
    if (it == subs_.end()) return;
    targets.assign(it->second.begin(), it->second.end());
  }
  for (auto& sub : targets) sub->Close();
}

size_t ProgressHub::watchers() const {
  std::lock_guard<std::mutex> lock(mu_);
  size_t n = 0;
  for (const auto& [id, set] : subs_) n += set.size();
  return n;
}

}  // namespace laminate::server
