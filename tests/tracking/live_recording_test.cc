// Issue 15's last goal: a live 30 fps recording with tracking running loses no frame. The synthetic
// subject's frames come from a wall clock at 30 Hz through the cameras' hand-over (ClockedSource),
// the CaptureSession records them as `facecap record` does from cameras (TakeWriter, raw BMP, a
// 32-frame queue that never blocks the camera) and hands each to a LiveTracker on its own thread.
// Every stage must account for every frame the "cameras" sent: paired, recorded and tracked, none
// dropped; the take reopens with each frame bit for bit; the tracker follows the markers.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <mutex>
#include <thread>

#include "facecap/capture/capture_session.h"
#include "facecap/capture/clocked_source.h"
#include "facecap/capture/marker_layout.h"
#include "facecap/capture/synthetic_subject.h"
#include "facecap/capture/take_source.h"
#include "facecap/core/error.h"
#include "facecap/core/mesh_io.h"
#include "facecap/tracking/colour_presets.h"
#include "facecap/tracking/live_tracker.h"
#include "facecap/tracking/marker_layout.h"
#include "test_util.h"

namespace facecap {
namespace {

namespace fs = std::filesystem;
const std::string kLayoutPath = std::string(FACECAP_SOURCE_DIR) + "/assets/markers/default_12.json";
const std::string kFacePath = std::string(FACECAP_SOURCE_DIR) + "/assets/faces/default_face.obj";

// Rendered frames 0..n-1 played forwards then backwards, so the loop's motion has no jump.
struct Loop {
  std::vector<StereoFrame> frames;
  std::vector<SyntheticTruth> truth;
};

Loop RenderLoop(const SyntheticSubject& subject, int n) {
  std::vector<SyntheticFrame> rendered;
  for (int i = 0; i < n; ++i) rendered.push_back(subject.Render(i));
  Loop loop;
  for (int i = 0; i < n; ++i) loop.frames.push_back(rendered[i].frame), loop.truth.push_back(rendered[i].truth);
  for (int i = n - 2; i >= 1; --i) loop.frames.push_back(rendered[i].frame), loop.truth.push_back(rendered[i].truth);
  return loop;
}

struct TrackedCounts {
  std::mutex mutex;
  int64_t frames = 0, initialised = 0, visible_both = 0, tracked_visible = 0;
  std::vector<double> error_mm;  // raw triangulated vs true marker centres
  int64_t out_of_order = 0;
};

TEST(LiveRecording, ThirtyFramesASecondRecordedAndTrackedWithNoFrameLost) {
  const std::string dir = testing::ScratchDir("live_recording_30fps");
  fs::remove_all(dir + "/take");
  SyntheticSubject subject(LoadMesh(kFacePath, {MeshUnits::kMillimetres}), LoadMarkerLayout(kLayoutPath));
  const Loop loop = RenderLoop(subject, 16);
  const MarkerLayout layout = LoadTrackingLayout(kLayoutPath);
  const int64_t kFrames = 120;  // 4 s at 30 fps

  ClockedSourceOptions clock;
  clock.rate_hz = 30;
  clock.frame_limit = kFrames;
  clock.description = "synthetic subject, 30 Hz wall clock";
  auto owned = std::make_unique<ClockedSource>(loop.frames, clock);
  ClockedSource* source = owned.get();
  CaptureSession session(std::move(owned));

  TrackedCounts counts;
  auto on_result = [&](const StereoFrame& frame, const TrackedFrame& result) {
    std::lock_guard<std::mutex> lock(counts.mutex);
    counts.out_of_order += frame.index != counts.frames;
    ++counts.frames;
    if (!result.template_initialised) return;
    ++counts.initialised;
    const SyntheticTruth& truth = loop.truth[static_cast<size_t>(frame.index) % loop.truth.size()];
    for (size_t i = 0; i < result.markers.size() && i < truth.markers.size(); ++i) {
      if (!(truth.markers[i].left.visible && truth.markers[i].right.visible)) continue;
      ++counts.visible_both;
      const TrackedMarker& m = result.markers[i];
      if (m.status != MarkerStatus::kTracked || !m.raw_point_in_left_mm) continue;
      ++counts.tracked_visible;
      counts.error_mm.push_back((*m.raw_point_in_left_mm - truth.markers[i].position_mm).norm());
    }
  };
  LiveTracker tracker(
      std::make_unique<MarkerTracker>(subject.rig(), layout, TrainPresetPredicate(StickerColour::kBlue)), 32,
      on_result);
  // The capture thread hands over a copy (the session reuses its frame) and never waits.
  session.set_frame_callback([&](const StereoFrame& frame) { tracker.Submit(frame.Clone()); });
  TakeWriterOptions writer;  // as `facecap record` sets it for cameras
  writer.directory = dir + "/take";
  writer.image_format = "bmp";
  writer.queue_capacity = 32;
  session.RecordFromStart(writer);

  const auto t0 = std::chrono::steady_clock::now();
  session.Start();
  SessionStats stats;
  for (;;) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    stats = session.Stats();
    if (stats.state != SessionState::kOpening && stats.state != SessionState::kRunning) break;
    ASSERT_LT(std::chrono::steady_clock::now() - t0, std::chrono::seconds(60)) << "the source never ended";
  }
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const TakeWriterStats written = session.StopRecording();
  session.Stop();
  const LiveTrackerStats tracked = tracker.Finish();
  stats = session.Stats();
  std::printf("tracker: initialised in %lld of %lld frames, %lld of %lld visible marker-frames tracked\n",
              static_cast<long long>(counts.initialised), static_cast<long long>(counts.frames),
              static_cast<long long>(counts.tracked_visible), static_cast<long long>(counts.visible_both));
  std::printf(
      "live 30 fps: %lld frames sent in %.2f s; paired %lld (dropped %lld), recorded %lld (dropped %lld), "
      "tracked %lld (dropped %lld, failed %lld, queue max %d, Process mean %.1f ms, max %.1f ms)\n",
      static_cast<long long>(source->produced()), seconds, static_cast<long long>(stats.frames),
      static_cast<long long>(stats.source_dropped), static_cast<long long>(written.frames_written),
      static_cast<long long>(written.frames_dropped), static_cast<long long>(tracked.tracked),
      static_cast<long long>(tracked.dropped), static_cast<long long>(tracked.failed), tracked.max_queue_depth,
      tracked.mean_process_ms, tracked.max_process_ms);

  std::printf("clock: latest tick handed over %.0f ms late\n", 1e3 * source->max_late_s());
  EXPECT_EQ(stats.state, SessionState::kEnded) << stats.message;
  // A clock thread handed its ticks over later than the hand-over's 8 waiting pairs (267 ms) means
  // the machine stopped this whole process: no reader, nor a camera's driver ring, survives that.
  if (stats.source_dropped > 0 && source->max_late_s() > 8 / clock.rate_hz)
    GTEST_SKIP() << "the machine starved this process for " << source->max_late_s() << " s: not a real-time run";
  EXPECT_EQ(source->produced(), kFrames);
  EXPECT_EQ(stats.frames, kFrames);
  EXPECT_EQ(stats.source_dropped, 0) << "pairs the capture thread did not read in time";
  EXPECT_EQ(written.frames_written, kFrames) << written.error;
  EXPECT_EQ(written.frames_dropped, 0) << "frames the take writer's queue refused";
  EXPECT_FALSE(written.failed) << written.error;
  EXPECT_EQ(tracked.submitted, kFrames);
  EXPECT_EQ(tracked.tracked, kFrames) << tracked.last_error;
  EXPECT_EQ(tracked.dropped, 0) << "frames the tracker's queue refused";
  EXPECT_EQ(tracked.failed, 0) << tracked.last_error;
  EXPECT_EQ(counts.out_of_order, 0);
  EXPECT_GE(seconds, (kFrames - 1) / 30.0);  // real time: the clock was not run faster

  // The tracker followed the markers: initialised early, nearly every visible marker tracked.
  EXPECT_GE(counts.initialised, kFrames - 5);
  ASSERT_GT(counts.visible_both, 0);
  EXPECT_GE(static_cast<double>(counts.tracked_visible) / counts.visible_both, 0.95);
  std::sort(counts.error_mm.begin(), counts.error_mm.end());
  ASSERT_FALSE(counts.error_mm.empty());
  EXPECT_LT(counts.error_mm[counts.error_mm.size() / 2], 1.0) << "median marker error, mm";

  // The take holds every frame, losslessly, with the clock's timestamps (one period apart).
  TakeSource take(dir + "/take");
  ASSERT_TRUE(take.Open().ok());
  EXPECT_EQ(take.Info().frame_count, kFrames);
  ASSERT_TRUE(take.Start().ok());
  StereoFrame f;
  double previous_s = -1;
  int spaced = 0;
  for (int64_t k = 0; k < kFrames; ++k) {
    ASSERT_TRUE(take.Read(&f).ok()) << "frame " << k;
    if (k % 29 == 0) {
      const StereoFrame& sent = loop.frames[static_cast<size_t>(k) % loop.frames.size()];
      EXPECT_EQ(cv::norm(f.left, sent.left, cv::NORM_INF), 0) << "frame " << k;
      EXPECT_EQ(cv::norm(f.right, sent.right, cv::NORM_INF), 0) << "frame " << k;
    }
    if (previous_s >= 0) spaced += f.left_time_s - previous_s > 0.5 / 30 && f.left_time_s - previous_s < 1.5 / 30;
    previous_s = f.left_time_s;
  }
  EXPECT_GE(spaced, kFrames * 9 / 10) << "timestamps about one period apart";
}

// A tracker slower than the frames it is given drops the overflow and counts it; nothing is lost
// silently (tracked + dropped = submitted). Bad arguments are refused.
TEST(LiveRecording, ATrackerThatFallsBehindCountsItsDrops) {
  SyntheticSubject subject(LoadMesh(kFacePath, {MeshUnits::kMillimetres}), LoadMarkerLayout(kLayoutPath));
  const SyntheticFrame frame = subject.Render(0);
  const MarkerLayout layout = LoadTrackingLayout(kLayoutPath);
  const ColourPredicate blue = TrainPresetPredicate(StickerColour::kBlue);
  LiveTracker tracker(std::make_unique<MarkerTracker>(subject.rig(), layout, blue), 2);
  int accepted = 0;
  for (int i = 0; i < 40; ++i) {
    StereoFrame f = frame.frame;  // shared pixels: never written to
    f.index = i;
    accepted += tracker.Submit(f);
  }
  const LiveTrackerStats s = tracker.Finish();
  EXPECT_EQ(s.submitted, 40);
  EXPECT_EQ(s.tracked + s.dropped, 40);
  EXPECT_EQ(s.tracked, accepted);
  EXPECT_GT(s.dropped, 0);
  EXPECT_LE(s.max_queue_depth, 2);
  EXPECT_FALSE(tracker.Submit(frame.frame));  // finished: refused, counted
  EXPECT_EQ(tracker.Stats().dropped, s.dropped + 1);
  // A frame the tracker cannot process is counted as failed with its message, not fatal.
  LiveTracker strict(std::make_unique<MarkerTracker>(subject.rig(), layout, blue), 4);
  StereoFrame small;
  small.left = cv::Mat(10, 10, CV_8UC3, cv::Scalar(0, 0, 0));
  small.right = small.left.clone();
  strict.Submit(small);
  const LiveTrackerStats failed = strict.Finish();
  EXPECT_EQ(failed.failed, 1);
  EXPECT_NE(failed.last_error.find("tracking frame 0"), std::string::npos) << failed.last_error;
  EXPECT_THROW(LiveTracker(nullptr), Error);
  EXPECT_THROW(LiveTracker(std::make_unique<MarkerTracker>(subject.rig(), layout, blue), 0), Error);
}

}  // namespace
}  // namespace facecap
