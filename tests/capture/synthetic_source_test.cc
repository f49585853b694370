// The synthetic subject as a source, driven by a CaptureSession that records it; calibration views.
#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>
#include <thread>

#include "facecap/capture/calibration_views.h"
#include "facecap/capture/capture_session.h"
#include "facecap/capture/synthetic_source.h"
#include "facecap/capture/take_source.h"
#include "facecap/capture/take_writer.h"
#include "facecap/capture/test_head_mesh.h"
#include "facecap/core/error.h"

namespace facecap {
namespace {

using Code = SourceStatus::Code;

std::shared_ptr<const SyntheticSubject> SmallSubject() {
  const Mesh head = MakeTestHead({75, 100, 90, 22, 11, -5, 32, 28});
  SyntheticOptions o;
  o.rig.width_px = 320;
  o.rig.height_px = 240;
  o.rig.focal_px = 385;
  o.seed = 5;
  return std::make_shared<SyntheticSubject>(head, DefaultMarkerLayoutFor(head), o);
}

TEST(SyntheticSourceTest, ReadsSeeksEndsAndKeepsTruth) {
  auto subject = SmallSubject();
  SyntheticSource source(subject, 4);
  StereoFrame f;
  EXPECT_EQ(source.Read(&f).code, Code::kNotOpen);
  ASSERT_TRUE(source.Open().ok());
  ASSERT_TRUE(source.Start().ok());
  EXPECT_EQ(source.Info().width_px, 320);
  EXPECT_EQ(source.Info().frame_count, 4);
  EXPECT_EQ(source.LastTruth().frame, -1);
  ASSERT_TRUE(source.Seek(2).ok());
  ASSERT_TRUE(source.Read(&f).ok());
  EXPECT_EQ(f.index, 2);
  EXPECT_EQ(source.LastTruth().frame, 2);
  EXPECT_EQ(cv::norm(f.left, subject->Render(2).frame.left, cv::NORM_INF), 0);
  ASSERT_TRUE(source.Read(&f).ok());
  EXPECT_EQ(source.Read(&f).code, Code::kEndOfStream);
  EXPECT_THROW(SyntheticSource(subject, 0), Error);
  EXPECT_THROW(SyntheticSource(nullptr, 3), Error);
}

TEST(CaptureSessionTest, RecordsASyntheticTakeWithTruth) {
  auto subject = SmallSubject();
  // Paced at the recorded 30 Hz so recording can start while frames are still coming.
  auto source = std::make_unique<SyntheticSource>(subject, 10, PlaybackOptions{false, PlaybackRate::kRecorded});
  SyntheticSource* raw = source.get();
  CaptureSession session(std::move(source));
  session.set_truth_provider([raw](const StereoFrame&) { return SyntheticTruthToJson(raw->LastTruth()); });
  // Record from the very first frame: start recording from the frame callback once running.
  const std::string dir = std::string(FACECAP_TEST_TMP) + "/capture_session/take";
  std::filesystem::remove_all(dir);
  EXPECT_THROW(session.StartRecording({dir}), Error);  // not running yet
  session.Start();
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(20);
  while (session.Stats().state != SessionState::kEnded && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  const SessionStats stats = session.Stats();
  EXPECT_EQ(stats.state, SessionState::kEnded);
  EXPECT_EQ(stats.frames, 10);
  EXPECT_EQ(stats.info.kind, SourceKind::kSynthetic);
  StereoFrame latest;
  int64_t last = -1;
  ASSERT_TRUE(session.LatestFrame(&latest, &last));
  EXPECT_EQ(last, 9);
  EXPECT_FALSE(session.LatestFrame(&latest, &last));  // nothing newer

  // Play the same source again (it rewinds) while recording.
  raw->Seek(0);
  session.Start();
  while (session.Stats().state == SessionState::kOpening) std::this_thread::sleep_for(std::chrono::milliseconds(1));
  session.StartRecording({dir});
  EXPECT_TRUE(session.Stats().recording);
  while (session.Stats().state == SessionState::kRunning) std::this_thread::sleep_for(std::chrono::milliseconds(1));
  const TakeWriterStats written = session.StopRecording();
  EXPECT_GE(written.frames_written, 5);  // ~0.33 s of frames, recording began within the first few
  EXPECT_EQ(written.frames_dropped, 0);
  {
    TakeSource take(dir);
    ASSERT_TRUE(take.Open().ok());
    EXPECT_TRUE(take.metadata().complete);
    EXPECT_EQ(take.Info().frame_count, written.frames_written);
    ASSERT_TRUE(take.Truth(0).has_value());
    const SyntheticTruth t = SyntheticTruthFromJson(*take.Truth(0), "truth");
    EXPECT_EQ(t.markers.size(), 12u);
    EXPECT_EQ(take.timestamps()[0].source_index, t.frame);  // truth matches the recorded frame
  }
}

TEST(CaptureSessionTest, OpenFailureBecomesErrorState) {
  CaptureSession session(std::make_unique<TakeSource>("/nonexistent/take"));
  session.Start();
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(5);
  while (session.Stats().state == SessionState::kOpening && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  const SessionStats s = session.Stats();
  EXPECT_EQ(s.state, SessionState::kError);
  EXPECT_NE(s.message.find("no take metadata"), std::string::npos) << s.message;
  EXPECT_THROW(CaptureSession(nullptr), Error);
}

// Plays `take` to its end (or an error) and returns the last stats.
SessionStats PlayToTheEnd(const std::string& take, PlaybackOptions options) {
  CaptureSession session(std::make_unique<TakeSource>(take, options));
  session.Start();
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(20);
  for (;;) {
    const SessionState state = session.Stats().state;
    if (state == SessionState::kEnded || state == SessionState::kError) break;
    if (std::chrono::steady_clock::now() > deadline) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  return session.Stats();
}

TEST(CaptureSessionTest, ADamagedFrameOfATakeIsSkippedAndCounted) {
  const std::string dir = std::string(FACECAP_TEST_TMP) + "/capture_session/damaged";
  std::filesystem::remove_all(dir);
  {
    SyntheticSource source(SmallSubject(), 4);
    ASSERT_TRUE(source.Open().ok());
    ASSERT_TRUE(source.Start().ok());
    TakeMetadata meta;
    meta.width_px = source.Info().width_px;
    meta.height_px = source.Info().height_px;
    TakeWriterOptions options{dir};
    options.block_when_full = true;
    TakeWriter writer(options, meta);
    writer.Open();
    StereoFrame f;
    while (source.Read(&f).ok()) writer.Push(f);
    ASSERT_EQ(writer.Close().frames_written, 4);
  }
  std::filesystem::resize_file(TakeImagePath(dir, true, 1), 40);
  const SessionStats played = PlayToTheEnd(dir, {});
  EXPECT_EQ(played.state, SessionState::kEnded) << played.message;
  EXPECT_EQ(played.frames, 3);
  EXPECT_EQ(played.source_dropped, 2);  // the damaged pair
  // Every frame damaged, looping: the session stops with the reason instead of spinning.
  for (int i = 0; i < 4; ++i) std::filesystem::resize_file(TakeImagePath(dir, true, i), 40);
  const SessionStats looped = PlayToTheEnd(dir, PlaybackOptions{true, PlaybackRate::kAsFastAsPossible});
  EXPECT_EQ(looped.state, SessionState::kError);
  EXPECT_NE(looped.message.find("cannot read the image"), std::string::npos) << looped.message;
}

TEST(CalibrationViewsTest, ChessboardCornersLandOnTruth) {
  const VirtualRig vr = MakeVirtualRig();
  const PlanarTarget board = ParseTargetSpec("chessboard:9x6:25");
  CalibrationViewOptions o;
  o.views = 3;
  o.seed = 11;
  o.max_tilt_rad = 0.4;
  const std::vector<CalibrationView> views = RenderCalibrationViews(board, vr.rig, vr.left_from_centre, o);
  ASSERT_EQ(views.size(), 3u);
  double worst = 0;
  for (const CalibrationView& v : views) {
    ASSERT_EQ(v.left_px.size(), board.points_mm.size());
    for (int cam = 0; cam < 2; ++cam) {
      cv::Mat grey;
      cv::cvtColor(cam == 0 ? v.frame.left : v.frame.right, grey, cv::COLOR_BGR2GRAY);
      std::vector<cv::Point2f> corners;
      ASSERT_TRUE(cv::findChessboardCorners(grey, cv::Size(9, 6), corners)) << "view " << v.frame.index;
      cv::cornerSubPix(grey, corners, cv::Size(5, 5), cv::Size(-1, -1),
                       cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 50, 1e-3));
      const auto& truth = cam == 0 ? v.left_px : v.right_px;
      // OpenCV may order the corners from either end: match each detected corner to the nearest truth.
      for (const cv::Point2f& c : corners) {
        double best = 1e9;
        for (const Eigen::Vector2d& t : truth) best = std::min(best, (Eigen::Vector2d(c.x, c.y) - t).norm());
        worst = std::max(worst, best);
      }
    }
  }
  std::printf("chessboard corners vs truth projections: max %.3f px\n", worst);
  EXPECT_LT(worst, 0.3);
  // Same seed, same views.
  const auto again = RenderCalibrationViews(board, vr.rig, vr.left_from_centre, o);
  EXPECT_EQ(cv::norm(again[2].frame.right, views[2].frame.right, cv::NORM_INF), 0);
  const nlohmann::json j = CalibrationViewTruthToJson(board, views[0]);
  EXPECT_EQ(j["left_px"].size(), board.points_mm.size());
  EXPECT_EQ(j["target"], "chessboard:9x6:25");
}

TEST(CalibrationViewsTest, Circles30AndBadInput) {
  const VirtualRig vr = MakeVirtualRig();
  const PlanarTarget circles = ParseTargetSpec("circles30");
  CalibrationViewOptions o;
  o.views = 2;
  const auto views = RenderCalibrationViews(circles, vr.rig, vr.left_from_centre, o);
  ASSERT_EQ(views.size(), 2u);
  EXPECT_EQ(views[0].left_px.size(), 30u);
  EXPECT_TRUE(views[1].frame.IsValid());
  CalibrationViewOptions near = o;
  near.min_distance_mm = near.max_distance_mm = 60;  // the target cannot fit at 6 cm
  EXPECT_THROW(RenderCalibrationViews(circles, vr.rig, vr.left_from_centre, near), Error);
  CalibrationViewOptions bad = o;
  bad.views = 0;
  EXPECT_THROW(RenderCalibrationViews(circles, vr.rig, vr.left_from_centre, bad), Error);
}

}  // namespace
}  // namespace facecap
