// The live path of issue 13 on the Session, no display: a live synthetic source, a tracker on the
// session's frame tap, the tracked frames handed straight to the run's worker (live_feed.h), each
// solved frame streamed from the worker's thread (live_link.h) to liblo's real oscdump on the
// loopback. The capture -> sent latency of every packet is measured and recorded; its size is the
// benchmark's business (bench/live_link_bench.cc), not asserted here.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <set>
#include <thread>

#include "../stream/oscdump.h"
#include "live_tracker.h"

namespace facecap::session {
namespace {

namespace fs = std::filesystem;
using facecap::testing::Oscdump;
using facecap::testing::TapTracker;

// Polls (publishing the tracker's newest frame, as the Track step does) until `done` or `seconds`.
template <typename Done>
bool PollUntil(Session& s, TapTracker& tracker, double seconds, Done done) {
  const auto give_up = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  while (std::chrono::steady_clock::now() < give_up) {
    if (auto m = tracker.TakeLatest()) s.PublishTrackedMarkers(std::move(*m));
    s.Poll();
    if (done()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(30));  // a slow UI: ~30 polls a second
  }
  return done();
}

TEST(SessionLiveStream, EveryLiveFrameIsStreamedFromTheWorkerWithItsLatencyMeasured) {
  if (!facecap::testing::HaveOscdump()) GTEST_SKIP() << "liblo's oscdump (liblo-tools) is not installed";
  Session s;
  ASSERT_TRUE(s.Wait(s.LoadMesh(DefaultFacePath())));
  SourceRequest source;
  source.seed = 3;
  ASSERT_TRUE(s.Wait(s.OpenSource(source)));
  ASSERT_TRUE(s.source().truth_rig);
  TapTracker tracker(s, *s.source().truth_rig);

  // The tracker's neutral makes the live markers the ones to map.
  ASSERT_TRUE(PollUntil(s, tracker, 20, [&] { return s.mapping().source == MarkerSource::kLive; }))
      << "no neutral from the live tracker";
  ASSERT_TRUE(s.Wait(s.Suggest()));
  s.AcceptAllPairs();
  ASSERT_TRUE(s.FitRbf().converged);

  const int port = facecap::testing::FreeUdpPort();
  const fs::path dir = fs::path(FACECAP_TEST_TMP) / "session_live_stream";
  fs::create_directories(dir);
  Oscdump dump(port, (dir / "oscdump.txt").string());
  ASSERT_TRUE(dump.running());
  StreamRequest request;
  request.port = port;
  request.format = stream::StreamFormat::kFacecap;
  ASSERT_TRUE(s.StartStream(request).ok);
  ASSERT_TRUE(s.StartRun({}).ok);
  ASSERT_TRUE(PollUntil(s, tracker, 20, [&] { return s.streaming().stats.frames_sent >= 12; }));
  s.StopRun();
  PollUntil(s, tracker, 0.5, [] { return false; });
  const stream::StreamStats st = s.streaming().link->stats();
  const std::vector<PacketLatency> packets = s.streaming().link->RecentLatencies();
  const int64_t forwarded = s.live_feed()->forwarded();
  s.StopStream();
  dump.Stop();

  // The tracker's thread handed the frames to the worker itself (none waited for a poll), and
  // each performed frame was solved, recorded and sent once.
  EXPECT_GE(forwarded, st.frames_sent - 1);  // the frame published before the run began came by the poll
  const PerformanceRecording& rec = *s.recording().recording;
  std::set<int64_t> recorded;
  for (const RecordedFrame& f : rec.frames) EXPECT_TRUE(recorded.insert(f.index).second) << "frame " << f.index;
  EXPECT_EQ(st.frames_sent, static_cast<int64_t>(packets.size()));
  EXPECT_EQ(st.send_errors, 0);
  EXPECT_LE(std::abs(st.frames_sent - rec.frame_count()), 1);  // the last may be still in flight at Stop

  // Every packet's latency is recorded: finite, not negative, in the order of the frames.
  ASSERT_GE(packets.size(), 12u);
  for (size_t i = 0; i < packets.size(); ++i) {
    EXPECT_TRUE(std::isfinite(packets[i].latency_ms));
    EXPECT_GE(packets[i].latency_ms, 0.0);
    if (i > 0) {
      EXPECT_GT(packets[i].frame, packets[i - 1].frame);
    }
  }
  EXPECT_TRUE(std::isfinite(st.latency_median_ms));
  EXPECT_GE(st.latency_p95_ms, st.latency_median_ms);
  EXPECT_GE(st.latency_max_ms, st.latency_p95_ms);
  EXPECT_GT(st.packets_per_s, 0.0);

  // What oscdump received: one /facecap/frame per packet, with the frames the latencies name.
  std::vector<int64_t> received;
  for (const auto& m : dump.Messages())
    if (m.path == "/facecap/frame") received.push_back(std::stoll(m.args.at(0)));
  ASSERT_EQ(received.size(), packets.size());
  for (size_t i = 0; i < packets.size(); ++i) EXPECT_EQ(received[i], packets[i].frame);
}

TEST(SessionLiveStream, AFeedWithNoLiveRunForwardsNothing) {
  Session s;
  TrackedMarkers m;
  m.frame_index = 4;
  m.in_head_mm.assign(12, Eigen::Vector3d::Zero());
  EXPECT_FALSE(s.live_feed()->Push(m));  // no run attached
  EXPECT_EQ(s.live_feed()->forwarded(), 0);
  EXPECT_EQ(s.live_feed()->last_forwarded(), -1);
  TrackedMarkers none;  // nothing tracked yet
  EXPECT_FALSE(s.live_feed()->Push(none));
}

TEST(SessionLiveStream, AFrameTapStampsEachFrameWithItsCaptureTime) {
  FrameTap tap;
  StereoFrame f;
  f.left_time_s = 1.0;
  tap.Deliver(f);  // nobody listens: harmless
  EXPECT_FALSE(tap.subscribed());
  double got_s = -1;
  const int token = tap.Subscribe([&](const StereoFrame&, double captured_s) { got_s = captured_s; });
  EXPECT_TRUE(tap.subscribed());
  f.left_time_s = 1.5;
  const double before_s = perform::SteadyClockNowS();
  tap.Deliver(f);
  // A source with a clock of its own: captured when the capture thread got it.
  EXPECT_GE(got_s, before_s);
  EXPECT_LE(got_s, perform::SteadyClockNowS());
  // A camera stamping on the host's clock: its own stamp.
  f.left_time_s = perform::SteadyClockNowS() - 0.004;
  FrameTap camera;
  camera.Subscribe([&](const StereoFrame&, double captured_s) { got_s = captured_s; });
  camera.Deliver(f);
  EXPECT_NEAR(got_s, f.left_time_s, 1e-9);
  tap.Unsubscribe(token + 1);  // a stale token leaves the subscriber
  EXPECT_TRUE(tap.subscribed());
  tap.Unsubscribe(token);
  EXPECT_FALSE(tap.subscribed());
}

}  // namespace
}  // namespace facecap::session
