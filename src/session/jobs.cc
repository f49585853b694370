#include "facecap/session/jobs.h"

#include <chrono>
#include <exception>

#include "facecap/core/error.h"

namespace facecap::session {

namespace internal {
struct JobRecord {
  std::string name;
  JobContext context;
  std::function<void()> done;
  std::atomic<bool> work_finished{false};
  std::atomic<JobState> state{JobState::kRunning};
  mutable std::mutex mutex;
  std::string message;           // the failure
  std::exception_ptr exception;  // what the work or `done` threw (null: refused, or ok)
  std::thread thread;
  void Fail(const std::string& text, std::exception_ptr thrown = nullptr) {
    std::lock_guard<std::mutex> lock(mutex);
    message = text;
    exception = std::move(thrown);
  }
  std::exception_ptr Exception() const {
    std::lock_guard<std::mutex> lock(mutex);
    return exception;
  }
  std::string Message() const {
    std::lock_guard<std::mutex> lock(mutex);
    return message;
  }
};
}  // namespace internal

void JobContext::SetStage(const std::string& stage) {
  std::lock_guard<std::mutex> lock(mutex_);
  stage_ = stage;
}

std::string JobContext::Stage() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return stage_;
}

const char* JobStateName(JobState state) {
  switch (state) {
    case JobState::kRunning: return "running";
    case JobState::kSucceeded: return "ok";
    case JobState::kFailed: return "failed";
    case JobState::kCancelled: return "cancelled";
  }
  return "?";
}

namespace {
const std::string kNoName;
}

const std::string& JobHandle::name() const { return record_ ? record_->name : kNoName; }
JobState JobHandle::state() const { return record_ ? record_->state.load() : JobState::kCancelled; }
std::string JobHandle::message() const { return record_ ? record_->Message() : std::string(); }
float JobHandle::progress() const {
  if (!record_) return 0.f;
  return ok() ? 1.f : record_->context.progress.load();
}
std::string JobHandle::stage() const { return record_ ? record_->context.Stage() : std::string(); }
void JobHandle::RethrowIfFailed() const {
  if (!record_ || state() == JobState::kSucceeded) return;
  if (state() == JobState::kRunning) throw Error(name() + ": still running");
  if (state() == JobState::kCancelled) throw Error(name() + ": cancelled");
  if (const std::exception_ptr thrown = record_->Exception()) std::rethrow_exception(thrown);
  throw Error(record_->Message());
}
void JobHandle::Cancel() const {
  if (record_) record_->context.cancelled = true;
}

JobQueue::~JobQueue() {
  for (auto& job : jobs_) {
    job->context.cancelled = true;
    job->done = nullptr;
  }
  for (auto& job : jobs_) {
    if (job->thread.joinable()) job->thread.join();
    job->state = JobState::kCancelled;
  }
}

JobHandle JobQueue::Submit(const std::string& name, std::function<void(JobContext&)> work, std::function<void()> done) {
  auto job = std::make_shared<internal::JobRecord>();
  job->name = name;
  job->done = std::move(done);
  internal::JobRecord* raw = job.get();
  raw->thread = std::thread([raw, work = std::move(work)] {
    try {
      work(raw->context);
    } catch (const std::exception& e) {
      raw->Fail(e.what(), std::current_exception());
    } catch (...) {
      raw->Fail("unknown error", std::current_exception());
    }
    raw->work_finished = true;
  });
  jobs_.push_back(job);
  return JobHandle(job);
}

JobHandle JobQueue::Finished(const std::string& name, const std::string& message, bool already_logged) {
  auto job = std::make_shared<internal::JobRecord>();
  job->name = name;
  job->work_finished = true;
  if (message.empty()) {
    job->state = JobState::kSucceeded;
  } else {
    job->Fail(message);
    job->state = JobState::kFailed;
    if (!already_logged) log_->Error(name + ": " + message);
  }
  return JobHandle(job);
}

void JobQueue::Poll() {
  // `done` may submit new jobs: take the finished ones out first.
  std::vector<std::shared_ptr<internal::JobRecord>> finished;
  for (auto it = jobs_.begin(); it != jobs_.end();) {
    if ((*it)->work_finished) {
      finished.push_back(*it);
      it = jobs_.erase(it);
    } else {
      ++it;
    }
  }
  for (auto& job : finished) {
    if (job->thread.joinable()) job->thread.join();
    std::string failure = job->Message();
    if (failure.empty() && job->context.cancelled) {
      job->state = JobState::kCancelled;
      continue;
    }
    if (failure.empty() && job->done) {
      try {
        job->done();
      } catch (const std::exception& e) {
        failure = e.what();
        job->Fail(failure, std::current_exception());
      }
    }
    if (!failure.empty()) log_->Error(job->name + ": " + failure);
    job->state = failure.empty() ? JobState::kSucceeded : JobState::kFailed;
  }
}

std::vector<JobHandle> JobQueue::Running() const {
  std::vector<JobHandle> r;
  for (const auto& job : jobs_) r.push_back(JobHandle(job));
  return r;
}

void JobQueue::Wait(const JobHandle& handle) {
  while (handle.running()) {
    Poll();
    if (handle.running()) std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
}

void JobQueue::WaitAll() {
  while (!jobs_.empty()) {
    Poll();
    if (!jobs_.empty()) std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
}

}  // namespace facecap::session
