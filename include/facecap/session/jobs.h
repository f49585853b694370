// Background jobs: heavy work (loading, calibration, solving, exporting) runs on a worker thread so
// the caller stays responsive. Each submission returns a JobHandle that says how the job ended
// (ok, failed with a message, cancelled), its progress, and takes a cancel request; nobody has to
// guess from "the queue is idle". A job's exception becomes a logged error, never an abort.
// Display-free: the studio polls the queue once per UI frame, tests and command-line tools wait.
#pragma once

#include <atomic>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "facecap/session/log.h"

namespace facecap::session {

// What a running job sees: where to report progress, and whether it was asked to stop.
struct JobContext {
  std::atomic<float> progress{0.f};  // 0..1
  std::atomic<bool> cancelled{false};
  // Replaces the stage text a progress bar shows beside the job's name ("detecting", "refining").
  void SetStage(const std::string& stage);
  std::string Stage() const;

 private:
  mutable std::mutex mutex_;
  std::string stage_;
};

enum class JobState { kRunning, kSucceeded, kFailed, kCancelled };
const char* JobStateName(JobState state);

namespace internal {
struct JobRecord;
}

// A submitted job as its submitter sees it. Copyable and cheap; a default handle refers to no job
// (never running, not ok). The state changes only in JobQueue::Poll (on the polling thread), after
// the job's `done` ran, so "ok" means the result is in place.
class JobHandle {
 public:
  JobHandle() = default;
  bool valid() const { return record_ != nullptr; }
  const std::string& name() const;
  JobState state() const;
  bool running() const { return state() == JobState::kRunning; }
  bool ok() const { return state() == JobState::kSucceeded; }
  bool failed() const { return state() == JobState::kFailed; }
  bool cancelled() const { return state() == JobState::kCancelled; }
  bool finished() const { return valid() && !running(); }
  std::string message() const;  // why it failed; empty otherwise
  float progress() const;       // 0..1 (1 once succeeded)
  std::string stage() const;
  void Cancel() const;  // asks the work to stop (it checks JobContext::cancelled)
  bool SameJob(const JobHandle& other) const { return record_ == other.record_; }  // both refer to one job
  // For synchronous callers (the command-line tools), once finished: nothing when ok; else throws
  // what the work threw (the same exception, so its type and text reach the caller as if the work
  // had run inline), or facecap::Error with the message of an operation refused before any work
  // (or "NAME: cancelled"). A default handle never throws.
  void RethrowIfFailed() const;

 private:
  friend class JobQueue;
  explicit JobHandle(std::shared_ptr<internal::JobRecord> record) : record_(std::move(record)) {}
  std::shared_ptr<internal::JobRecord> record_;
};

class JobQueue {
 public:
  explicit JobQueue(Log* log) : log_(log) {}
  ~JobQueue();  // cancels and joins every job (their `done` does not run; handles read cancelled)
  JobQueue(const JobQueue&) = delete;
  JobQueue& operator=(const JobQueue&) = delete;

  // Runs `work` on a new worker thread. `done` runs later on the polling thread (in Poll) if the
  // work returned normally and was not cancelled; then the handle reads ok. An exception thrown by
  // `work` or `done` fails the job: its message is logged as an error naming the job.
  JobHandle Submit(const std::string& name, std::function<void(JobContext&)> work, std::function<void()> done = {});
  // A job that is already over: ok (`message` empty) or failed with `message` (logged unless
  // `already_logged`). For operations refused before any work starts or done at once, so their
  // caller still gets a handle to report.
  JobHandle Finished(const std::string& name, const std::string& message = {}, bool already_logged = false);
  // Called once per UI frame (or by Wait): finishes completed jobs, runs their `done`.
  void Poll();
  // The running jobs, for progress bars.
  std::vector<JobHandle> Running() const;
  bool Idle() const { return jobs_.empty(); }
  // Polls until `handle` has finished (or at once when it is not valid).
  void Wait(const JobHandle& handle);
  // Polls until no job runs, including jobs that finished jobs' `done` submitted.
  void WaitAll();

 private:
  Log* log_;
  std::vector<std::shared_ptr<internal::JobRecord>> jobs_;
};

}  // namespace facecap::session
