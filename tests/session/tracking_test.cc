// The tracker as a part of the Session, with no display: the live worker fed frame by frame
// publishes the markers Map and Perform use, a recorded take tracked by TrackTake gives the same
// markers frame for frame (one way to build the tracker), and bad input is refused by name.
// Known truth: a rendered take of the paper's 12-marker layout through a known rig.
#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <set>
#include <thread>

#include "facecap/core/error.h"
#include "facecap/session/session.h"
#include "tracking/synthetic_take.h"

namespace facecap::session {
namespace {

constexpr int kFrames = 8;

std::vector<StereoFrame> RenderTake(const StereoRig& rig, const MarkerLayout& layout, int frames,
                                    std::vector<testing::TakeFrame>* truth) {
  std::vector<StereoFrame> out;
  for (int f = 0; f < frames; ++f) {
    truth->push_back(testing::RenderTakeFrame(rig, layout, f, {}));
    StereoFrame s;
    s.left = truth->back().left;
    s.right = truth->back().right;
    s.index = f;
    s.left_time_s = s.right_time_s = f / 30.0;
    out.push_back(s);
  }
  return out;
}

// A finite take in memory, as a recorded take reads. Frames in `damaged` fail to read, as a
// damaged file of a recorded take does (PlaybackSource: the next read goes on after it).
class FramesSource : public StereoSource {
 public:
  explicit FramesSource(std::vector<StereoFrame> frames, std::set<size_t> damaged = {}, bool can_seek = true)
      : frames_(std::move(frames)), damaged_(std::move(damaged)), can_seek_(can_seek) {}
  SourceStatus Open() override { return SourceStatus::Ok(); }
  SourceStatus Start() override { return SourceStatus::Ok(); }
  SourceStatus Stop() override { return SourceStatus::Ok(); }
  bool CanSeek() const override { return can_seek_; }
  SourceStatus Read(StereoFrame* frame, double) override {
    if (next_ >= frames_.size()) return SourceStatus::Make(SourceStatus::Code::kEndOfStream, "end");
    if (damaged_.count(next_)) {
      return SourceStatus::Make(SourceStatus::Code::kIoError, "left/" + std::to_string(next_++) + ".png: damaged");
    }
    *frame = frames_[next_++];
    return SourceStatus::Ok();
  }
  SourceInfo Info() const override {
    SourceInfo info;
    info.kind = SourceKind::kImageSequence;
    info.rate_hz = 30;
    info.frame_count = static_cast<int64_t>(frames_.size());
    return info;
  }

 private:
  std::vector<StereoFrame> frames_;
  std::set<size_t> damaged_;
  bool can_seek_ = true;
  size_t next_ = 0;
};

std::string WriteLayout(const MarkerLayout& layout, const std::string& name) {
  std::filesystem::create_directories(FACECAP_TEST_TMP);
  const std::string path = std::string(FACECAP_TEST_TMP) + "/" + name;
  std::ofstream(path) << MarkerLayoutToJson(layout).dump(1);
  return path;
}

// A session with an open source (the studio opens one before tracking), the test rig in use and
// the paper's layout; the filter off so each frame's markers are the tracker's raw output.
void Prepare(Session& s, const StereoRig& rig, const MarkerLayout& layout) {
  SourceRequest request;
  request.choice = SourceChoice::kSyntheticTarget;
  ASSERT_TRUE(s.Wait(s.OpenSource(request)));
  s.UseRig(rig, "");
  ASSERT_TRUE(s.UseTrackingLayout(WriteLayout(layout, "tracking_test_layout.json")).ok);
  TrackerOptions options;
  options.filter.kind = FilterKind::kNone;
  options.neutral_frames = 3;
  s.SetTrackerOptions(options);
  s.SetTrackingFromCapture(false);  // the test's frames, not the open source's
}

// Hands one frame to the live tracker and polls until its result is the session's markers.
const TrackSnapshot* TrackOne(Session& s, const StereoFrame& frame) {
  s.TrackFrame(frame, frame.index, perform::CaptureClock());
  for (int i = 0; i < 2000; ++i) {
    s.Poll();
    const auto& snap = s.tracking().snapshot;
    if (snap && snap->has_frame && snap->result.index == frame.index && s.markers().frame_index == frame.index)
      return snap.get();
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  return nullptr;
}

TEST(SessionTracking, TheLiveTrackerPublishesTheMarkersAndTheNeutral) {
  const StereoRig rig = testing::TestRig(true);
  const MarkerLayout layout = testing::PaperLayout();
  std::vector<testing::TakeFrame> truth;
  const std::vector<StereoFrame> frames = RenderTake(rig, layout, kFrames, &truth);
  Session s;
  Prepare(s, rig, layout);
  EXPECT_EQ(s.tracking().worker, nullptr);  // made at the first frame
  for (int f = 0; f < kFrames; ++f) {
    const TrackSnapshot* snap = TrackOne(s, frames[f]);
    ASSERT_NE(snap, nullptr) << "frame " << f;
    const TrackedMarkers& m = s.markers();
    ASSERT_EQ(m.names, layout.Names());
    double err = 0;
    for (int i = 0; i < layout.size(); ++i) {
      ASSERT_TRUE(m.in_camera_mm[i].has_value()) << layout.markers[i].name << " frame " << f;
      err += (*m.in_camera_mm[i] - truth[f].in_camera[i]).norm();
    }
    EXPECT_LT(err / layout.size(), 0.1) << "frame " << f;
  }
  EXPECT_NE(s.tracking().worker, nullptr);
  EXPECT_EQ(s.tracking().rig_description, "the calibrated rig (this session)");
  // Three neutral frames captured from the first: Map takes the live neutral when no take is loaded.
  ASSERT_TRUE(s.markers().HasNeutral());
  EXPECT_EQ(s.mapping().source, MarkerSource::kLive);
  EXPECT_EQ(s.mapping().names, layout.Names());

  // A new layout drops the tracker and the markers it published; the next frame builds it again.
  const int worker_revision = s.tracking().worker_revision;
  ASSERT_TRUE(s.UseTrackingLayout(WriteLayout(layout, "tracking_test_layout2.json")).ok);
  EXPECT_EQ(s.tracking().worker, nullptr);
  EXPECT_GT(s.tracking().worker_revision, worker_revision);
  EXPECT_EQ(s.markers().frame_index, -1);
  // Closing the source drops it too.
  ASSERT_NE(TrackOne(s, frames[0]), nullptr);
  s.CloseSource();
  s.Poll();
  EXPECT_EQ(s.tracking().worker, nullptr);
}

TEST(SessionTracking, ATakeTrackedWholeGivesTheLiveTrackersMarkersFrameForFrame) {
  const StereoRig rig = testing::TestRig(true);
  const MarkerLayout layout = testing::PaperLayout();
  for (uint32_t seed : {1u, 2u}) {
    std::vector<testing::TakeFrame> truth;
    std::vector<StereoFrame> frames;
    testing::TakeOptions o;
    o.expression_mm = 3;
    for (int f = 0; f < kFrames; ++f) {
      truth.push_back(testing::RenderTakeFrame(rig, layout, f, o, seed));
      StereoFrame sf;
      sf.left = truth.back().left;
      sf.right = truth.back().right;
      sf.index = f;
      sf.left_time_s = sf.right_time_s = f / 30.0;
      frames.push_back(sf);
    }
    Session batch;
    Prepare(batch, rig, layout);
    auto take = std::make_shared<TrackedTake>();
    batch.WaitOrThrow(batch.TrackTake(std::make_shared<FramesSource>(frames), 30.0, take));
    ASSERT_EQ(take->frames.size(), frames.size());
    EXPECT_EQ(take->first_initialised, 0);
    EXPECT_EQ(take->rate_hz, 30.0);
    ASSERT_EQ(take->stats.size(), static_cast<size_t>(layout.size()));
    EXPECT_EQ(take->stats[0].tracked, kFrames);

    Session live;
    Prepare(live, rig, layout);
    for (int f = 0; f < kFrames; ++f) {
      const TrackSnapshot* snap = TrackOne(live, frames[f]);
      ASSERT_NE(snap, nullptr);
      for (int i = 0; i < layout.size(); ++i) {
        const TrackedMarker& a = take->frames[f].markers[i];
        const TrackedMarker& b = snap->result.markers[i];
        EXPECT_EQ(a.status, b.status);
        ASSERT_TRUE(a.point_in_left_mm && b.point_in_left_mm);
        EXPECT_EQ(*a.point_in_left_mm, *b.point_in_left_mm) << "seed " << seed << " frame " << f << " marker " << i;
        EXPECT_LT((*a.point_in_left_mm - truth[f].in_camera[i]).norm(), 0.3);
      }
    }
  }
}

TEST(SessionTracking, ADamagedFrameOfATakeCostsThatFrameOnly) {
  const StereoRig rig = testing::TestRig(true);
  const MarkerLayout layout = testing::PaperLayout();
  std::vector<testing::TakeFrame> truth;
  const std::vector<StereoFrame> frames = RenderTake(rig, layout, kFrames, &truth);
  Session s;
  Prepare(s, rig, layout);
  auto take = std::make_shared<TrackedTake>();
  s.WaitOrThrow(s.TrackTake(std::make_shared<FramesSource>(frames, std::set<size_t>{3, 4}), 30.0, take));
  ASSERT_EQ(take->frames.size(), frames.size());
  EXPECT_EQ(take->unreadable_frames, 2);
  ASSERT_FALSE(take->warnings.empty());
  EXPECT_EQ(take->warnings[0].first, 3);
  EXPECT_NE(take->warnings[0].second.find("left/3.png: damaged"), std::string::npos) << take->warnings[0].second;
  for (int f = 0; f < kFrames; ++f) {
    const TrackedFrame& tf = take->frames[f];
    EXPECT_EQ(tf.index, f);
    EXPECT_NEAR(tf.time_s, f / 30.0, 1e-9);
    ASSERT_EQ(tf.markers.size(), static_cast<size_t>(layout.size()));
    for (int i = 0; i < layout.size(); ++i) {
      if (f == 3 || f == 4) {
        EXPECT_EQ(tf.markers[i].status, MarkerStatus::kLost);
        EXPECT_FALSE(tf.markers[i].point_in_left_mm);
      } else {  // tracked again the frame after, where the truth is
        EXPECT_EQ(tf.markers[i].status, MarkerStatus::kTracked) << "frame " << f << " marker " << i;
        ASSERT_TRUE(tf.markers[i].point_in_left_mm);
        EXPECT_LT((*tf.markers[i].point_in_left_mm - truth[f].in_camera[i]).norm(), 0.3);
      }
    }
  }
  EXPECT_EQ(take->stats[0].lost, 2);
  EXPECT_EQ(take->stats[0].tracked, kFrames - 2);
  // A source that cannot go on past a bad frame (a live one) fails with the frame's reason.
  const JobHandle live = s.TrackTake(std::make_shared<FramesSource>(frames, std::set<size_t>{2}, false), 30.0, take);
  EXPECT_FALSE(s.Wait(live));
  EXPECT_NE(live.message().find("reading frame 2: left/2.png: damaged"), std::string::npos) << live.message();
  // A take that is mostly damaged gives up, saying how many frames could not be read.
  std::set<size_t> most;
  std::vector<StereoFrame> long_take(frames.begin(), frames.begin() + 2);
  long_take.resize(14);
  for (size_t f = 2; f < long_take.size(); ++f) most.insert(f);
  const JobHandle damaged = s.TrackTake(std::make_shared<FramesSource>(long_take, most), 30.0, take);
  EXPECT_FALSE(s.Wait(damaged));
  EXPECT_NE(damaged.message().find("11 unreadable frames: giving up"), std::string::npos) << damaged.message();
}

TEST(SessionTracking, BadInputIsRefusedByNameAndKeepsWhatWasThere) {
  const StereoRig rig = testing::TestRig(true);
  const MarkerLayout layout = testing::PaperLayout();
  Session s;
  // No source: frames are ignored, nothing is built.
  std::vector<testing::TakeFrame> truth;
  const std::vector<StereoFrame> frames = RenderTake(rig, layout, 1, &truth);
  s.TrackFrame(frames[0], 0, perform::CaptureClock());
  s.Poll();
  EXPECT_EQ(s.tracking().worker, nullptr);
  EXPECT_EQ(s.markers().frame_index, -1);
  // A layout file that does not exist: refused with its name; the layout in use stays.
  Prepare(s, rig, layout);
  const Status bad = s.UseTrackingLayout("/nonexistent/layout.json");
  EXPECT_FALSE(bad.ok);
  EXPECT_NE(bad.message.find("/nonexistent/layout.json"), std::string::npos) << bad.message;
  EXPECT_EQ(s.tracking().layout.name, layout.name);
  // Bad options throw before anything changes.
  TrackerOptions options;
  options.neutral_frames = 0;
  EXPECT_THROW(s.SetTrackerOptions(options), Error);
  EXPECT_EQ(s.tracking().options.neutral_frames, 3);
  // Frames of another size than the rig's: no tracker, and the reason.
  StereoFrame small;
  small.left = cv::Mat(120, 160, CV_8UC3, cv::Scalar(90, 120, 160));
  small.right = small.left.clone();
  s.TrackFrame(small, 1, perform::CaptureClock());
  EXPECT_EQ(s.tracking().worker, nullptr);
  EXPECT_NE(s.tracking().error.find("160x120"), std::string::npos) << s.tracking().error;
  s.RetryTracking();
  EXPECT_TRUE(s.tracking().error.empty());
  // A take with no rig in use is refused; an empty take fails saying so.
  Session no_rig;
  auto take = std::make_shared<TrackedTake>();
  const JobHandle refused = no_rig.TrackTake(std::make_shared<FramesSource>(frames), 30.0, take);
  EXPECT_TRUE(refused.failed());
  EXPECT_NE(refused.message().find("rig"), std::string::npos);
  const JobHandle empty = s.TrackTake(std::make_shared<FramesSource>(std::vector<StereoFrame>{}), 30.0, take);
  EXPECT_FALSE(s.Wait(empty));
  EXPECT_EQ(empty.message(), "the take has no frames");
  EXPECT_THROW(empty.RethrowIfFailed(), Error);
}

}  // namespace
}  // namespace facecap::session
