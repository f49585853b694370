#include "facecap/tracking/live_tracker.h"

#include <algorithm>
#include <chrono>

#include "facecap/core/error.h"

namespace facecap {

LiveTracker::LiveTracker(std::unique_ptr<MarkerTracker> tracker, int queue_capacity, ResultCallback on_result)
    : tracker_(std::move(tracker)), capacity_(queue_capacity), on_result_(std::move(on_result)) {
  if (!tracker_) throw Error("live tracker: no tracker");
  if (queue_capacity < 1) throw Error("live tracker: queue_capacity must be >= 1");
  thread_ = std::thread(&LiveTracker::Run, this);
}

LiveTracker::~LiveTracker() { Finish(); }

bool LiveTracker::Submit(StereoFrame frame) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    ++stats_.submitted;
    if (finishing_ || static_cast<int>(queue_.size()) >= capacity_) {
      ++stats_.dropped;
      return false;
    }
    queue_.push_back(std::move(frame));
    stats_.max_queue_depth = std::max(stats_.max_queue_depth, static_cast<int>(queue_.size()));
  }
  wake_.notify_one();
  return true;
}

void LiveTracker::Run() {
  for (;;) {
    StereoFrame frame;
    {
      std::unique_lock<std::mutex> lock(mutex_);
      wake_.wait(lock, [&] { return finishing_ || !queue_.empty(); });
      if (queue_.empty()) return;  // finishing and drained
      frame = std::move(queue_.front());
      queue_.pop_front();
    }
    const auto t0 = std::chrono::steady_clock::now();
    std::string error;
    TrackedFrame result;
    try {
      result = tracker_->Process(frame);
    } catch (const std::exception& e) {
      error = "tracking frame " + std::to_string(frame.index) + ": " + e.what();
    }
    const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    if (error.empty() && on_result_) on_result_(frame, result);
    std::lock_guard<std::mutex> lock(mutex_);
    if (!error.empty()) {
      ++stats_.failed;
      stats_.last_error = error;
      continue;
    }
    ++stats_.tracked;
    total_process_ms_ += ms;
    stats_.mean_process_ms = total_process_ms_ / static_cast<double>(stats_.tracked);
    stats_.max_process_ms = std::max(stats_.max_process_ms, ms);
  }
}

LiveTrackerStats LiveTracker::Finish() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    finishing_ = true;
  }
  wake_.notify_all();
  if (thread_.joinable()) thread_.join();
  std::lock_guard<std::mutex> lock(mutex_);
  return stats_;
}

LiveTrackerStats LiveTracker::Stats() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return stats_;
}

}  // namespace facecap
