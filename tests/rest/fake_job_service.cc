#include "tests/rest/fake_job_service.h"

#include <algorithm>
#include <chrono>
#include <deque>
#include <limits>
#include <utility>

#include "absl/strings/match.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/strip.h"
#include "absl/time/clock.h"
#include "google/protobuf/util/time_util.h"
#include "server/common/tsan_handoff.h"

namespace laminate::testing {
namespace {

using v1::Job;

bool IsFinal(Job::State state) {
  return state == Job::SUCCEEDED || state == Job::FAILED ||
         state == Job::CANCELLED;
}

// "code-N": every method fails with code N.
bool ForcedCode(const std::string& id, grpc::Status* status) {
  absl::string_view rest = id;
  int code = 0;
  if (!absl::ConsumePrefix(&rest, "code-") || !absl::SimpleAtoi(rest, &code)) {
    return false;
  }
  *status = grpc::Status(static_cast<grpc::StatusCode>(code),
                         absl::StrCat("forced code ", code));
  return true;
}

class SeriesWriter final : public grpc::ServerWriteReactor<v1::TimeSeriesChunk> {
 public:
  SeriesWriter(std::vector<v1::TimeSeriesChunk> chunks, int fail_after)
      : chunks_(std::move(chunks)), fail_after_(fail_after) {
    Next();
  }
  void OnWriteDone(bool ok) override {
    server::TakeOver(this);
    if (!ok) {
      server::HandOff(this);
      Finish(grpc::Status(grpc::StatusCode::CANCELLED, "write failed"));
      return;
    }
    Next();
  }
  void OnDone() override {
    server::TakeOver(this);
    delete this;
  }

 private:
  // HandOff after the last write to a member, right before the operation.
  void Next() {
    if (fail_after_ >= 0 && next_ == static_cast<size_t>(fail_after_)) {
      server::HandOff(this);
      Finish(grpc::Status(grpc::StatusCode::INTERNAL, "store read failed"));
    } else if (next_ < chunks_.size()) {
      v1::TimeSeriesChunk* chunk = &chunks_[next_++];
      server::HandOff(this);
      StartWrite(chunk);
    } else {
      server::HandOff(this);
      Finish(grpc::Status::OK);
    }
  }
  std::vector<v1::TimeSeriesChunk> chunks_;
  const int fail_after_;
  size_t next_ = 0;
};

}  // namespace

class FakeJobService::Watcher final
    : public grpc::ServerWriteReactor<v1::JobEvent> {
 public:
  explicit Watcher(FakeJobService* service) : service_(service) { server::HandOff(this); }

  void Push(v1::JobEvent event) {
    {
      server::MutexLock lock(&mu_);
      if (finish_pending_) return;
      const bool final = event.has_state_change() &&
                         IsFinal(event.state_change().state());
      queue_.push_back(std::move(event));
      if (final) finish_pending_ = true;
    }
    Pump();
  }
  void EndWith(grpc::Status status) {
    {
      server::MutexLock lock(&mu_);
      if (finish_pending_) return;
      finish_pending_ = true;
      finish_status_ = std::move(status);
    }
    Pump();
  }
  void Drop() {
    {
      server::MutexLock lock(&mu_);
      queue_.clear();
      finish_pending_ = true;
      finish_status_ = grpc::Status(grpc::StatusCode::UNAVAILABLE, "dropped");
    }
    Pump();
  }

  void OnWriteDone(bool ok) override {
    server::TakeOver(this);
    {
      server::MutexLock lock(&mu_);
      writing_ = false;
      if (ok) service_->events_written_.fetch_add(1);
      if (!ok) {
        queue_.clear();
        finish_pending_ = true;
        finish_status_ = grpc::Status(grpc::StatusCode::CANCELLED, "gone");
      }
    }
    Pump();
  }
  void OnCancel() override {
    server::TakeOver(this);
    {
      server::MutexLock lock(&mu_);
      queue_.clear();
      finish_pending_ = true;
      finish_status_ = grpc::Status(grpc::StatusCode::CANCELLED, "cancelled");
    }
    Pump();
  }
  void OnDone() override {
    server::TakeOver(this);
    service_->RemoveWatcher(this);
    delete this;
  }

 private:
  void Pump() {
    enum { kNone, kWrite, kFinish } action = kNone;
    grpc::Status status;
    {
      server::MutexLock lock(&mu_);
      if (finished_ || writing_) return;
      if (!queue_.empty()) {
        current_ = std::move(queue_.front());
        queue_.pop_front();
        writing_ = true;
        action = kWrite;
      } else if (finish_pending_) {
        finished_ = true;
        status = finish_status_;
        action = kFinish;
      }
    }
    if (action == kWrite) server::StartWriteHandedOff(this, &current_);
    if (action == kFinish) {
      server::HandOff(this);
      Finish(status);
    }
  }

  FakeJobService* const service_;
  server::Mutex mu_;
  std::deque<v1::JobEvent> queue_ ABSL_GUARDED_BY(mu_);
  bool writing_ ABSL_GUARDED_BY(mu_) = false;
  bool finish_pending_ ABSL_GUARDED_BY(mu_) = false;
  bool finished_ ABSL_GUARDED_BY(mu_) = false;
  grpc::Status finish_status_ ABSL_GUARDED_BY(mu_);
  v1::JobEvent current_;
};

FakeJobService::FakeJobService() = default;

FakeJobService::~FakeJobService() {
  std::vector<std::thread> runners;
  {
    server::MutexLock lock(&mu_);
    shutting_down_ = true;
    runners.swap(runners_);
  }
  for (std::thread& t : runners) t.join();
}

void FakeJobService::set_auto_run(bool on, int steps) {
  server::MutexLock lock(&mu_);
  auto_run_ = on;
  auto_steps_ = steps;
}

grpc::ServerUnaryReactor* FakeJobService::Reply(
    grpc::CallbackServerContext* context, grpc::Status status) {
  grpc::ServerUnaryReactor* reactor = context->DefaultReactor();
  reactor->Finish(std::move(status));
  return reactor;
}

void FakeJobService::Remember(grpc::CallbackServerContext* context) {
  const auto& metadata = context->client_metadata();
  auto it = metadata.find("authorization");
  server::MutexLock lock(&mu_);
  last_authorization_ =
      it == metadata.end() ? "" : std::string(it->second.data(), it->second.size());
}

std::string FakeJobService::last_authorization() {
  server::MutexLock lock(&mu_);
  return last_authorization_;
}

int FakeJobService::submit_calls() {
  server::MutexLock lock(&mu_);
  return submit_calls_;
}

void FakeJobService::AddEventLocked(const std::string& id, v1::JobEvent event) {
  auto it = jobs_.find(id);
  if (it == jobs_.end()) return;
  Entry& entry = it->second;
  event.set_job_id(id);
  event.set_sequence(static_cast<int64_t>(entry.events.size()) + 1);
  *event.mutable_time() = google::protobuf::util::TimeUtil::GetCurrentTime();
  if (event.has_state_change()) {
    entry.job.set_state(event.state_change().state());
  }
  if (event.has_progress()) {
    entry.job.set_fraction_done(event.progress().fraction_done());
    entry.job.set_simulated_time_s(event.progress().simulated_time_s());
  }
  entry.events.push_back(event);
  auto range = watcher_jobs_.equal_range(id);
  for (auto w = range.first; w != range.second; ++w) w->second->Push(event);
}

void FakeJobService::AddEvent(const std::string& id, v1::JobEvent event) {
  server::MutexLock lock(&mu_);
  AddEventLocked(id, std::move(event));
}

void FakeJobService::AddProgress(const std::string& id, double fraction) {
  v1::JobEvent event;
  event.mutable_progress()->set_fraction_done(fraction);
  event.mutable_progress()->set_simulated_time_s(fraction * 1e-4);
  event.mutable_progress()->set_projectile_velocity_m_s(500 * (1 - fraction));
  AddEvent(id, std::move(event));
}

void FakeJobService::AddStateChange(const std::string& id, Job::State state) {
  v1::JobEvent event;
  event.mutable_state_change()->set_state(state);
  event.mutable_state_change()->set_message(Job::State_Name(state));
  AddEvent(id, std::move(event));
}

void FakeJobService::InjectToWatchers(const std::string& id, v1::JobEvent event,
                                      bool then_finish) {
  server::MutexLock lock(&mu_);
  event.set_job_id(id);
  auto range = watcher_jobs_.equal_range(id);
  for (auto w = range.first; w != range.second; ++w) {
    w->second->Push(event);
    if (then_finish) w->second->EndWith(grpc::Status::OK);
  }
}

void FakeJobService::DropWatchers() {
  server::MutexLock lock(&mu_);
  for (Watcher* watcher : watchers_) watcher->Drop();
}

void FakeJobService::EndWatchers() {
  server::MutexLock lock(&mu_);
  for (Watcher* watcher : watchers_) watcher->EndWith(grpc::Status::OK);
}

int FakeJobService::events_written() { return events_written_.load(); }

int FakeJobService::watcher_count() {
  server::MutexLock lock(&mu_);
  return static_cast<int>(watchers_.size());
}

void FakeJobService::RemoveWatcher(Watcher* watcher) {
  server::MutexLock lock(&mu_);
  watchers_.erase(watcher);
  for (auto it = watcher_jobs_.begin(); it != watcher_jobs_.end();) {
    it = it->second == watcher ? watcher_jobs_.erase(it) : std::next(it);
  }
}

void FakeJobService::set_series_failure_after(int chunks) {
  server::MutexLock lock(&mu_);
  series_failure_after_ = chunks;
}

void FakeJobService::SetTimeSeries(const std::string& id, v1::TimeSeries series) {
  server::MutexLock lock(&mu_);
  jobs_[id].series = std::move(series);
}

std::string FakeJobService::CreateJob(Job::State state) {
  server::MutexLock lock(&mu_);
  std::string id = absl::StrCat("job-", next_id_++);
  Entry& entry = jobs_[id];
  entry.job.set_id(id);
  *entry.job.mutable_create_time() =
      google::protobuf::util::TimeUtil::GetCurrentTime();
  v1::JobEvent queued;
  queued.mutable_state_change()->set_state(Job::QUEUED);
  AddEventLocked(id, queued);
  if (state != Job::QUEUED) {
    v1::JobEvent event;
    event.mutable_state_change()->set_state(state);
    AddEventLocked(id, event);
  }
  if (state == Job::SUCCEEDED) {
    entry.job.mutable_summary()->set_outcome(v1::PERFORATED);
    entry.job.mutable_summary()->set_residual_velocity_m_s(123.5);
  }
  return id;
}

void FakeJobService::RunJob(std::string id) {
  int steps = 0;
  std::string name;
  {
    server::MutexLock lock(&mu_);
    steps = auto_steps_;
    name = jobs_[id].job.scene().name();
  }
  auto step = [&](auto&& body) {
    absl::SleepFor(absl::Milliseconds(20));
    server::MutexLock lock(&mu_);
    if (shutting_down_) return false;
    auto it = jobs_.find(id);
    if (it == jobs_.end() || IsFinal(it->second.job.state())) return false;
    body(it->second);
    return true;
  };
  auto state = [&](Job::State s) {
    v1::JobEvent event;
    event.mutable_state_change()->set_state(s);
    AddEventLocked(id, event);
  };
  if (!step([&](Entry&) { state(Job::RUNNING); })) return;
  for (int i = 1; i <= steps; ++i) {
    if (!step([&](Entry&) {
          v1::JobEvent event;
          event.mutable_progress()->set_fraction_done(double(i) / steps);
          event.mutable_progress()->set_simulated_time_s(1e-5 * i);
          event.mutable_progress()->set_projectile_velocity_m_s(600.0 - 10 * i);
          AddEventLocked(id, event);
        })) {
      return;
    }
  }
  step([&](Entry& entry) {
    if (name == "fail") {
      entry.job.set_error("numerically unstable");
      entry.job.set_failure_kind(v1::NUMERICAL);
      state(Job::FAILED);
    } else if (name == "cancel") {
      state(Job::CANCELLED);
    } else {
      entry.job.mutable_summary()->set_outcome(v1::PERFORATED);
      entry.job.mutable_summary()->set_residual_velocity_m_s(321.0);
      state(Job::SUCCEEDED);
    }
  });
}

grpc::ServerUnaryReactor* FakeJobService::SubmitJob(
    grpc::CallbackServerContext* context, const v1::SubmitJobRequest* request,
    v1::Job* reply) {
  Remember(context);
  server::MutexLock lock(&mu_);
  ++submit_calls_;
  if (!request->has_scene()) {
    return Reply(context, grpc::Status(grpc::StatusCode::INVALID_ARGUMENT,
                                       "scene: required"));
  }
  for (int i = 0; i < request->scene().plies_size(); ++i) {
    if (request->scene().plies(i).element_length_m() <= 0) {
      return Reply(context,
                   grpc::Status(grpc::StatusCode::INVALID_ARGUMENT,
                                absl::StrCat("plies[", i,
                                             "].element_length_m: must be > 0")));
    }
  }
  if (!request->request_id().empty()) {
    auto it = by_request_id_.find(request->request_id());
    if (it != by_request_id_.end()) {
      *reply = jobs_[it->second].job;
      return Reply(context, grpc::Status::OK);
    }
  }
  std::string id = absl::StrCat("job-", next_id_++);
  Entry& entry = jobs_[id];
  entry.job.set_id(id);
  *entry.job.mutable_scene() = request->scene();
  if (request->velocity_m_s() > 0) {
    entry.job.mutable_scene()->mutable_projectile()->set_velocity_m_s(
        request->velocity_m_s());
  }
  entry.job.mutable_labels()->insert(request->labels().begin(),
                                     request->labels().end());
  entry.job.set_request_id(request->request_id());
  *entry.job.mutable_create_time() =
      google::protobuf::util::TimeUtil::GetCurrentTime();
  if (!request->request_id().empty()) by_request_id_[request->request_id()] = id;
  v1::JobEvent queued;
  queued.mutable_state_change()->set_state(Job::QUEUED);
  AddEventLocked(id, queued);
  *reply = entry.job;
  if (auto_run_ && !shutting_down_) {
    runners_.emplace_back([this, id] { RunJob(id); });
  }
  return Reply(context, grpc::Status::OK);
}

grpc::ServerUnaryReactor* FakeJobService::GetJob(
    grpc::CallbackServerContext* context, const v1::GetJobRequest* request,
    v1::Job* reply) {
  Remember(context);
  grpc::Status forced;
  if (ForcedCode(request->id(), &forced)) return Reply(context, forced);
  server::MutexLock lock(&mu_);
  auto it = jobs_.find(request->id());
  if (it == jobs_.end()) {
    return Reply(context, grpc::Status(grpc::StatusCode::NOT_FOUND,
                                       absl::StrCat("job ", request->id(),
                                                    " not found")));
  }
  *reply = it->second.job;
  if (request->omit_scene()) reply->clear_scene();
  return Reply(context, grpc::Status::OK);
}

grpc::ServerUnaryReactor* FakeJobService::ListJobs(
    grpc::CallbackServerContext* context, const v1::ListJobsRequest* request,
    v1::ListJobsResponse* reply) {
  Remember(context);
  server::MutexLock lock(&mu_);
  std::vector<const Job*> matching;
  for (const auto& [id, entry] : jobs_) {
    if (request->state() != Job::STATE_UNSPECIFIED &&
        entry.job.state() != request->state()) {
      continue;
    }
    bool all = true;
    for (const std::string& selector : request->labels()) {
      size_t eq = selector.find('=');
      auto label = entry.job.labels().find(selector.substr(0, eq));
      all = all && label != entry.job.labels().end() &&
            label->second == selector.substr(eq + 1);
    }
    if (all) matching.push_back(&entry.job);
  }
  std::sort(matching.begin(), matching.end(), [](const Job* a, const Job* b) {
    return a->create_time().seconds() != b->create_time().seconds()
               ? a->create_time().seconds() < b->create_time().seconds()
               : a->create_time().nanos() < b->create_time().nanos();
  });
  size_t offset = 0;
  if (!request->page_token().empty() &&
      !absl::SimpleAtoi(request->page_token(), &offset)) {
    return Reply(context, grpc::Status(grpc::StatusCode::INVALID_ARGUMENT,
                                       "page_token: invalid"));
  }
  size_t size = request->page_size() > 0 ? request->page_size() : 50;
  for (size_t i = offset; i < matching.size() && i < offset + size; ++i) {
    *reply->add_jobs() = *matching[i];
  }
  if (offset + size < matching.size()) {
    reply->set_next_page_token(absl::StrCat(offset + size));
  }
  return Reply(context, grpc::Status::OK);
}

grpc::ServerUnaryReactor* FakeJobService::CancelJob(
    grpc::CallbackServerContext* context, const v1::CancelJobRequest* request,
    v1::Job* reply) {
  Remember(context);
  grpc::Status forced;
  if (ForcedCode(request->id(), &forced)) return Reply(context, forced);
  server::MutexLock lock(&mu_);
  auto it = jobs_.find(request->id());
  if (it == jobs_.end()) {
    return Reply(context, grpc::Status(grpc::StatusCode::NOT_FOUND, "no job"));
  }
  if (IsFinal(it->second.job.state())) {
    return Reply(context,
                 grpc::Status(grpc::StatusCode::FAILED_PRECONDITION,
                              absl::StrCat("job is already ",
                                           Job::State_Name(it->second.job.state()))));
  }
  v1::JobEvent event;
  event.mutable_state_change()->set_state(Job::CANCELLED);
  AddEventLocked(request->id(), event);
  *reply = it->second.job;
  return Reply(context, grpc::Status::OK);
}

grpc::ServerUnaryReactor* FakeJobService::DeleteJob(
    grpc::CallbackServerContext* context, const v1::DeleteJobRequest* request,
    v1::DeleteJobResponse* reply) {
  Remember(context);
  grpc::Status forced;
  if (ForcedCode(request->id(), &forced)) return Reply(context, forced);
  server::MutexLock lock(&mu_);
  auto it = jobs_.find(request->id());
  if (it == jobs_.end()) {
    return Reply(context, grpc::Status(grpc::StatusCode::NOT_FOUND, "no job"));
  }
  if (it->second.job.state() == Job::RUNNING) {
    return Reply(context, grpc::Status(grpc::StatusCode::FAILED_PRECONDITION,
                                       "job is RUNNING: cancel it first"));
  }
  jobs_.erase(it);
  return Reply(context, grpc::Status::OK);
}

grpc::ServerWriteReactor<v1::JobEvent>* FakeJobService::WatchJob(
    grpc::CallbackServerContext* context, const v1::WatchJobRequest* request) {
  auto* watcher = new Watcher(this);
  server::MutexLock lock(&mu_);
  auto it = jobs_.find(request->id());
  if (it == jobs_.end()) {
    watcher->EndWith(grpc::Status(grpc::StatusCode::NOT_FOUND, "no job"));
    return watcher;
  }
  watchers_.insert(watcher);
  watcher_jobs_.emplace(request->id(), watcher);
  for (const v1::JobEvent& event : it->second.events) {
    if (event.sequence() > request->after_sequence()) watcher->Push(event);
  }
  if (IsFinal(it->second.job.state())) watcher->EndWith(grpc::Status::OK);
  return watcher;
}

grpc::ServerUnaryReactor* FakeJobService::GetResult(
    grpc::CallbackServerContext* context, const v1::GetResultRequest* request,
    v1::GetResultResponse* reply) {
  Remember(context);
  grpc::Status forced;
  if (ForcedCode(request->id(), &forced)) return Reply(context, forced);
  server::MutexLock lock(&mu_);
  auto it = jobs_.find(request->id());
  if (it == jobs_.end()) {
    return Reply(context, grpc::Status(grpc::StatusCode::NOT_FOUND, "no job"));
  }
  if (it->second.job.state() != Job::SUCCEEDED) {
    return Reply(context,
                 grpc::Status(grpc::StatusCode::FAILED_PRECONDITION,
                              absl::StrCat("job is ",
                                           Job::State_Name(it->second.job.state()),
                                           ": no result")));
  }
  reply->set_job_id(request->id());
  *reply->mutable_summary() = it->second.job.summary();
  reply->set_cached(it->second.job.cached());
  return Reply(context, grpc::Status::OK);
}

grpc::ServerWriteReactor<v1::TimeSeriesChunk>* FakeJobService::GetTimeSeries(
    grpc::CallbackServerContext* context,
    const v1::GetTimeSeriesRequest* request) {
  std::vector<v1::TimeSeriesChunk> chunks;
  grpc::Status status;
  int fail_after = -1;
  {
    server::MutexLock lock(&mu_);
    fail_after = series_failure_after_;
    auto it = jobs_.find(request->id());
    if (it == jobs_.end()) {
      status = grpc::Status(grpc::StatusCode::NOT_FOUND, "no job");
    } else {
      const v1::TimeSeries& series = it->second.series;
      const int width = series.columns_size();
      std::vector<int> picked;
      auto index_of = [&](const std::string& name) {
        for (int c = 0; c < width; ++c) {
          if (series.columns(c) == name) return c;
        }
        return -1;
      };
      if (request->columns().empty()) {
        for (int c = 0; c < width; ++c) picked.push_back(c);
      } else {
        picked.push_back(index_of("time_s"));
        for (const std::string& name : request->columns()) {
          int c = index_of(name);
          if (c < 0) {
            status = grpc::Status(grpc::StatusCode::INVALID_ARGUMENT,
                                  absl::StrCat("columns: unknown column \"",
                                               name, "\""));
            break;
          }
          if (std::find(picked.begin(), picked.end(), c) == picked.end()) {
            picked.push_back(c);
          }
        }
      }
      if (status.ok() && width > 0) {
        const int time_col = index_of("time_s");
        const int rows = series.values_size() / width;
        const double end = request->end_time_s() > 0
                               ? request->end_time_s()
                               : std::numeric_limits<double>::infinity();
        const int chunk_rows = request->chunk_rows() > 0
                                   ? std::min(request->chunk_rows(), 10000)
                                   : 1000;
        v1::TimeSeriesChunk chunk;
        for (int c : picked) chunk.add_columns(series.columns(c));
        int in_chunk = 0;
        int64_t row_index = 0;
        for (int r = 0; r < rows; ++r) {
          double t = series.values(r * width + time_col);
          if (t < request->start_time_s() || t > end) continue;
          if (in_chunk == chunk_rows) {
            chunks.push_back(std::move(chunk));
            chunk = v1::TimeSeriesChunk();
            chunk.set_first_row(row_index);
            in_chunk = 0;
          }
          for (int c : picked) chunk.add_values(series.values(r * width + c));
          ++in_chunk;
          ++row_index;
        }
        chunks.push_back(std::move(chunk));
      }
    }
  }
  class Failing final : public grpc::ServerWriteReactor<v1::TimeSeriesChunk> {
   public:
    explicit Failing(grpc::Status s) { Finish(std::move(s)); }
    void OnDone() override { delete this; }
  };
  if (!status.ok()) return new Failing(status);
  return new SeriesWriter(std::move(chunks), fail_after);
}

FakeServer::FakeServer() {
  grpc::ServerBuilder builder;
  builder.AddListeningPort("127.0.0.1:0", grpc::InsecureServerCredentials(),
                           &port_);
  builder.RegisterService(&service_);
  builder.SetMaxReceiveMessageSize(64 << 20);
  builder.SetMaxSendMessageSize(64 << 20);
  server_ = builder.BuildAndStart();
}

FakeServer::~FakeServer() { Shutdown(); }

void FakeServer::Shutdown() {
  if (server_ != nullptr) {
    server_->Shutdown(std::chrono::system_clock::now() +
                      std::chrono::seconds(2));
    server_.reset();
  }
}

std::shared_ptr<grpc::Channel> FakeServer::InProcessChannel() {
  grpc::ChannelArguments args;
  args.SetMaxReceiveMessageSize(64 << 20);
  return server_->InProcessChannel(args);
}

std::string FakeServer::address() const {
  return absl::StrCat("127.0.0.1:", port_);
}

}  // namespace laminate::testing
