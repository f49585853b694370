// OSC streaming (stream/osc_streamer.h) with a real receiver: liblo's oscdump on the loopback gets
// one bundle per frame in the VMC and in facecap's address space, with the values sent; URLs,
// a local port in use and a host that does not resolve fail with clear messages.
#include "facecap/stream/osc_streamer.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <map>
#include <thread>

#include "facecap/core/error.h"
#include "oscdump.h"
#include "test_util.h"

namespace facecap::stream {
namespace {

using facecap::testing::Oscdump;

StreamFrame SampleFrame(int index) {
  StreamFrame f;
  f.index = index;
  f.time_s = index / 30.0;
  f.blend_names = {"jawOpen", "mouthSmileLeft", "eyeBlinkLeft"};
  f.blend_values = {0.5 + 0.01 * index, 0.25, 0.0};
  f.muscle_names = {"zygomatic_major_l", "frontalis_inner_l"};
  f.muscle_values = {0.25, 0.125};
  f.jaw_rad = 0.1;
  f.head.tracked = true;
  f.head.rotation = Eigen::Quaterniond(Eigen::AngleAxisd(0.2, Eigen::Vector3d::UnitY()));
  f.head.translation_mm = Eigen::Vector3d(10, 20, 30);
  f.markers = {{"brow_l", Eigen::Vector3d(1, 2, 3), "tracked"}, {"cheek_r", Eigen::Vector3d(4, 5, 6), "carried"}};
  return f;
}

TEST(OscUrl, ParsesHostPortAndLocalPort) {
  OscUrl u = ParseOscUrl("osc://127.0.0.1:39539");
  EXPECT_EQ(u.host, "127.0.0.1");
  EXPECT_EQ(u.port, 39539);
  EXPECT_EQ(u.local_port, 0);
  u = ParseOscUrl("osc.udp://localhost:9000/?from=9001");
  EXPECT_EQ(u.host, "localhost");
  EXPECT_EQ(u.local_port, 9001);
  u = ParseOscUrl("osc://[::1]:9000");
  EXPECT_EQ(u.host, "::1");
  EXPECT_EQ(ParseOscUrl(u.ToString()).port, 9000);
  for (const char* bad : {"", "127.0.0.1:9000", "http://host:80", "osc://host", "osc://:9000", "osc://host:0",
                          "osc://host:70000", "osc://host:90x", "osc://host:9000?to=1", "osc://[::1", "osc://a b:9"}) {
    try {
      ParseOscUrl(bad);
      ADD_FAILURE() << "accepted '" << bad << "'";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("--stream"), std::string::npos) << e.what();
    }
  }
  EXPECT_EQ(ParseStreamFormat("vmc"), StreamFormat::kVmc);
  EXPECT_EQ(ParseStreamFormat("facecap"), StreamFormat::kFacecap);
  EXPECT_FALSE(ParseStreamFormat("VMC2"));
}

TEST(OscStreamer, OscdumpReceivesVmcPerfectSyncOneBundlePerFrame) {
  if (!facecap::testing::HaveOscdump()) GTEST_SKIP() << "oscdump is not installed (Debian liblo-tools)";
  const std::string dir = facecap::testing::ScratchDir("osc_vmc");
  const int port = facecap::testing::FreeUdpPort();
  Oscdump dump(port, dir + "/dump.txt");
  ASSERT_TRUE(dump.running());
  OscStreamer streamer(ParseOscUrl("osc://127.0.0.1:" + std::to_string(port)), StreamFormat::kVmc);
  for (int f = 0; f < 5; ++f) ASSERT_TRUE(streamer.Send(SampleFrame(f)));
  dump.Stop();
  const auto messages = dump.Messages();
  std::map<std::string, int> count;
  for (const auto& m : messages) ++count[m.path];
  EXPECT_EQ(count["/VMC/Ext/OK"], 5) << dump.Text();
  EXPECT_EQ(count["/VMC/Ext/T"], 5);
  EXPECT_EQ(count["/VMC/Ext/Bone/Pos"], 5);
  EXPECT_EQ(count["/VMC/Ext/Blend/Val"], 15);
  EXPECT_EQ(count["/VMC/Ext/Blend/Apply"], 5);
  // Frame 3's values, in order: OK, T, Head, the channels, Apply.
  const size_t per_frame = 3 + 3 + 1;
  ASSERT_GE(messages.size(), 4 * per_frame);
  const auto* m = &messages[3 * per_frame];
  EXPECT_EQ(m[0].path, "/VMC/Ext/OK");
  EXPECT_EQ(m[0].types, "iiii");
  EXPECT_EQ(m[1].path, "/VMC/Ext/T");
  EXPECT_NEAR(m[1].Float(0), 0.1, 1e-6);
  EXPECT_EQ(m[2].types, "sfffffff");
  EXPECT_EQ(m[2].String(0), "Head");
  EXPECT_NEAR(m[2].Float(1), -0.010, 1e-6);  // Unity: X mirrored, metres
  EXPECT_NEAR(m[2].Float(3), 0.030, 1e-6);
  EXPECT_NEAR(m[2].Float(5), -std::sin(0.1), 1e-6);  // qy mirrored
  EXPECT_NEAR(m[2].Float(7), std::cos(0.1), 1e-6);
  EXPECT_EQ(m[3].String(0), "jawOpen");
  EXPECT_NEAR(m[3].Float(1), 0.53, 1e-6);
  EXPECT_EQ(m[6].path, "/VMC/Ext/Blend/Apply");
  const StreamStats s = streamer.stats();
  EXPECT_EQ(s.frames_sent, 5);
  EXPECT_EQ(s.send_errors, 0);
  EXPECT_TRUE(s.last_error.empty());
  EXPECT_GT(s.bytes_sent, 5u * 100);
  EXPECT_GE(s.latency_median_ms, 0.0);
}

TEST(OscStreamer, OscdumpReceivesFacecapsAddressSpace) {
  if (!facecap::testing::HaveOscdump()) GTEST_SKIP() << "oscdump is not installed (Debian liblo-tools)";
  const std::string dir = facecap::testing::ScratchDir("osc_facecap");
  const int port = facecap::testing::FreeUdpPort();
  const int local = facecap::testing::FreeUdpPort();
  Oscdump dump(port, dir + "/dump.txt");
  ASSERT_TRUE(dump.running());
  OscStreamer streamer(ParseOscUrl("osc://localhost:" + std::to_string(port) + "?from=" + std::to_string(local)),
                       StreamFormat::kFacecap);
  StreamFrame f = SampleFrame(7);
  f.capture_time_s = 123.5;
  ASSERT_TRUE(streamer.Send(f));
  dump.Stop();
  std::map<std::string, facecap::testing::OscMessage> by_path;
  for (const auto& m : dump.Messages()) by_path[m.path] = m;
  ASSERT_TRUE(by_path.count("/facecap/frame")) << dump.Text();
  EXPECT_EQ(by_path["/facecap/frame"].types, "idd");
  EXPECT_EQ(by_path["/facecap/frame"].args[0], "7");
  EXPECT_NEAR(by_path["/facecap/frame"].Float(2), 123.5, 1e-9);
  EXPECT_NEAR(by_path["/facecap/muscle/zygomatic_major_l"].Float(0), 0.25, 1e-7);
  EXPECT_NEAR(by_path["/facecap/jaw"].Float(0), 0.1, 1e-7);
  EXPECT_EQ(by_path["/facecap/head"].types, "fffffffi");
  EXPECT_NEAR(by_path["/facecap/head"].Float(1), std::sin(0.1), 1e-6);
  EXPECT_NEAR(by_path["/facecap/head"].Float(6), 30.0, 1e-5);
  EXPECT_NEAR(by_path["/facecap/blend/mouthSmileLeft"].Float(0), 0.25, 1e-7);
  EXPECT_EQ(by_path["/facecap/marker/cheek_r"].types, "fffs");
  EXPECT_NEAR(by_path["/facecap/marker/cheek_r"].Float(1), 5.0, 1e-6);
  EXPECT_EQ(by_path["/facecap/marker/cheek_r"].String(3), "carried");
}

TEST(OscStreamer, LocalPortInUseAndUnknownHostFailClearly) {
  const int port = facecap::testing::FreeUdpPort();
  // Hold a local port, then ask to send from it.
  const int fd = socket(AF_INET, SOCK_DGRAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_ANY);
  const int held = facecap::testing::FreeUdpPort();
  a.sin_port = htons(held);
  ASSERT_EQ(bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof(a)), 0);
  try {
    OscStreamer s(ParseOscUrl("osc://127.0.0.1:" + std::to_string(port) + "?from=" + std::to_string(held)),
                  StreamFormat::kVmc);
    ADD_FAILURE() << "sending from a port in use was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(std::to_string(held)), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("in use"), std::string::npos) << e.what();
  }
  close(fd);
  try {
    OscStreamer s(ParseOscUrl("osc://no-such-host.invalid:9000"), StreamFormat::kVmc);
    ADD_FAILURE() << "an unknown host was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("no-such-host.invalid"), std::string::npos) << e.what();
  }
}

TEST(ReplayClock, ReplaysAtTheTakesRate) {
  ReplayClock clock;
  const double start = clock.WaitUntil(10.0);
  const double due = clock.WaitUntil(10.05);
  EXPECT_NEAR(due - start, 0.05, 1e-9);
  EXPECT_GE(perform::SteadyClockNowS(), due - 1e-4);
  // A time already past (within max_behind_s) returns at once with its due time.
  const double late = clock.WaitUntil(10.048);
  EXPECT_NEAR(late - start, 0.048, 1e-9);
  EXPECT_EQ(clock.slips(), 0);
  // Far behind: the schedule slips to now, and later frames keep the take's rate from there.
  std::this_thread::sleep_for(std::chrono::milliseconds(60));
  const double slipped = clock.WaitUntil(10.0833);
  EXPECT_EQ(clock.slips(), 1);
  EXPECT_NEAR(slipped, perform::SteadyClockNowS(), 0.005);
  const double next = clock.WaitUntil(10.1166);
  EXPECT_NEAR(next - slipped, 0.0333, 1e-9);
}

}  // namespace
}  // namespace facecap::stream
