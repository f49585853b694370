#include "app/studio/jobs.h"

#include <exception>

namespace facecap::app {

JobQueue::~JobQueue() {
  for (auto& job : jobs_) job->context.cancelled = true;
  WaitAll();
}

void JobQueue::Submit(const std::string& name, std::function<void(JobContext&)> work,
                      std::function<void()> done) {
  auto job = std::make_unique<Job>();
  job->name = name;
  job->done = std::move(done);
  Job* raw = job.get();
  Log* log = log_;
  raw->thread = std::thread([raw, log, work = std::move(work)] {
    try {
      work(raw->context);
    } catch (const std::exception& e) {
      raw->failed = true;
      log->Error(raw->name + ": " + e.what());
    }
    raw->finished = true;
  });
  jobs_.push_back(std::move(job));
}

void JobQueue::Poll() {
  for (auto it = jobs_.begin(); it != jobs_.end();) {
    Job& job = **it;
    if (!job.finished) {
      ++it;
      continue;
    }
    if (job.thread.joinable()) job.thread.join();
    if (!job.failed && job.done) {
      try {
        job.done();
      } catch (const std::exception& e) {
        log_->Error(job.name + ": " + e.what());
      }
    }
    it = jobs_.erase(it);
  }
}

std::vector<std::pair<std::string, float>> JobQueue::Running() const {
  std::vector<std::pair<std::string, float>> r;
  for (const auto& job : jobs_) r.emplace_back(job->name, job->context.progress.load());
  return r;
}

void JobQueue::WaitAll() {
  for (auto& job : jobs_)
    if (job->thread.joinable()) job->thread.join();
  Poll();
}

}  // namespace facecap::app
