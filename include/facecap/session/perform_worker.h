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
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "facecap/core/camera.h"
#include "facecap/face/face_model.h"
#include "facecap/perform/arkit_channels.h"
#include "facecap/perform/character.h"
#include "facecap/perform/head_motion.h"
#include "facecap/perform/performance_pipeline.h"

namespace facecap::session {

using PerformClock = std::chrono::steady_clock;

struct PerformInput {
  int64_t index = 0;
  double time_s = 0;
  std::vector<std::optional<Eigen::Vector3d>> markers_in_head_mm;
  double capture_time_s = 0;  // capture time on the host's steady clock (perform/frame_latency.h)
  bool reset = false;         // forget the IK warm start first (a jump in the take)
  // Live frames: the head's pose from the markers seen in both the camera and the head frame
  // (perform::CameraFromHeadFromMarkers); nullopt for a marker take (the head holds identity).
  std::optional<Rigid3d> camera_from_head;
};

struct PerformOutput {
  perform::PerformedFrame frame;
  std::vector<std::optional<Eigen::Vector3d>> markers_in_head_mm;
  perform::HeadSample head;                   // the head's motion (perform::HeadMotion), made on the worker
  std::optional<perform::ArkitValues> arkit;  // the 52 ARKit channels (none when the mapper could not be built)
  std::vector<double> character_weights;      // a character's own blendshape weights (one per target), or empty
  // Per marker, as the tracker saw it ("tracked", "carried", "lost"), for the stream; empty:
  // tracked where markers_in_head_mm has a position.
  std::vector<std::string> marker_status;
};

// Everything the pipeline is built from; the model is shared with the Face step (read-only).
struct PerformConfig {
  std::shared_ptr<const face::FaceModel> face;
  perform::Correspondences correspondences;
  perform::Rbf3d rbf;
  std::vector<Eigen::Vector3d> neutral_in_head_mm;
  perform::PipelineOptions options;
  // A character with its own blendshapes (issue 13): its weights are solved every frame from the
  // same marker targets (perform::BlendshapeSolver, the ARKit channels as the prior) and its
  // blended mesh is the frame's positions_mm. The face model is then the rig carried onto its neutral.
  std::shared_ptr<const perform::Character> character;
  // Called on the worker's thread the moment a frame is solved, before it is queued for
  // TakeResults (the live link sends it from here: no wait for the UI's poll). Must not throw.
  std::function<void(const PerformOutput&)> on_solved;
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
  // The head's motion starts again (relative to the next measured frame): a new run.
  void RestartHead();

 private:
  void Run();
  PerformConfig config_;
  std::unique_ptr<perform::PerformancePipeline> pipeline_;
  std::unique_ptr<perform::ArkitMapper> arkit_;              // null when it could not be built
  std::unique_ptr<perform::BlendshapeSolver> shape_solver_;  // with a character only
  perform::HeadMotion head_;
  bool restart_head_ = false;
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
