// Background jobs: heavy work (loading, calibration, solving) runs on a worker thread so the UI
// stays responsive; a job's exception becomes a logged error, never an abort.
#pragma once

#include <atomic>
#include <functional>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "app/studio/log.h"

namespace facecap::app {

// What a running job sees: where to report progress, and whether the user cancelled it.
struct JobContext {
  std::atomic<float> progress{0.f};  // 0..1
  std::atomic<bool> cancelled{false};
};

class JobQueue {
 public:
  explicit JobQueue(Log* log) : log_(log) {}
  ~JobQueue();
  // Runs `work` on a new worker thread; `done` runs later on the UI thread (in Poll) if work
  // returned normally. A thrown exception is logged as an error naming the job.
  void Submit(const std::string& name, std::function<void(JobContext&)> work,
              std::function<void()> done = {});
  // Called once per UI frame: finishes completed jobs (runs their `done`).
  void Poll();
  // Name and progress of each running job, for progress bars.
  std::vector<std::pair<std::string, float>> Running() const;
  bool Busy() const { return !jobs_.empty(); }
  void WaitAll();

 private:
  struct Job {
    std::string name;
    JobContext context;
    std::function<void()> done;
    std::atomic<bool> finished{false};
    bool failed = false;
    std::thread thread;
  };
  Log* log_;
  std::vector<std::unique_ptr<Job>> jobs_;
};

}  // namespace facecap::app
