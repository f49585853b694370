// The Perform step's worker thread: markers in the head frame -> RBF map -> muscle IK -> deformed
// face (perform::PerformancePipeline), one frame at a time, off the UI thread. A one-slot mailbox:
// a frame that arrives while the previous one still waits replaces it and counts as dropped, so
// the face follows the newest markers instead of falling behind.
#pragma once

#include <Eigen/Core>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "facecap/face/face_model.h"
#include "facecap/perform/performance_pipeline.h"

namespace facecap::session {

using PerformClock = std::chrono::steady_clock;

struct PerformInput {
  int64_t index = 0;
  double time_s = 0;
  std::vector<std::optional<Eigen::Vector3d>> markers_in_head_mm;
  double capture_time_s = 0;  // capture time on the host's steady clock (perform/frame_latency.h)
  bool reset = false;         // forget the IK warm start first (a jump in the take)
};

struct PerformOutput {
  perform::PerformedFrame frame;
  std::vector<std::optional<Eigen::Vector3d>> markers_in_head_mm;
};

// Everything the pipeline is built from; the model is shared with the Face step (read-only).
struct PerformConfig {
  std::shared_ptr<const face::FaceModel> face;
  perform::Correspondences correspondences;
  perform::Rbf3d rbf;
  std::vector<Eigen::Vector3d> neutral_in_head_mm;
  perform::PipelineOptions options;
};

class PerformWorker {
 public:
  // Builds the pipeline (throws facecap::Error from PerformancePipeline for a bad config) and starts the thread.
  explicit PerformWorker(PerformConfig config);
  ~PerformWorker();  // stops and joins the thread
  PerformWorker(const PerformWorker&) = delete;
  PerformWorker& operator=(const PerformWorker&) = delete;

  static constexpr size_t kMaxPending = 4;
  void Submit(PerformInput input);           // never blocks
  std::vector<PerformOutput> TakeResults();  // every result since the last call, oldest first
  int64_t processed() const;
  int64_t dropped() const;
  std::string TakeError();  // a frame's error message, once
  const PerformConfig& config() const { return config_; }

 private:
  void Run();
  PerformConfig config_;
  std::unique_ptr<perform::PerformancePipeline> pipeline_;
  mutable std::mutex mutex_;
  std::condition_variable wake_;
  std::deque<PerformInput> pending_;
  std::vector<PerformOutput> results_;
  int64_t processed_ = 0, dropped_ = 0;
  std::string error_;
  bool stop_ = false;
  std::thread thread_;
};

}  // namespace facecap::session
