// Session::StartStream with the run: a replayed synthetic take streamed over OSC/UDP to a socket on
// the loopback (one datagram = one bundle per performed frame), and the bad input a user types.
#include <arpa/inet.h>
#include <fcntl.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstring>
#include <string>
#include <thread>
#include <vector>

#include "facecap/session/session.h"

namespace facecap::session {
namespace {

// A UDP socket bound to a free loopback port, read without blocking.
class UdpReceiver {
 public:
  UdpReceiver() {
    fd_ = socket(AF_INET, SOCK_DGRAM, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    bind(fd_, reinterpret_cast<sockaddr*>(&a), sizeof(a));
    socklen_t len = sizeof(a);
    getsockname(fd_, reinterpret_cast<sockaddr*>(&a), &len);
    port_ = ntohs(a.sin_port);
    fcntl(fd_, F_SETFL, O_NONBLOCK);
  }
  ~UdpReceiver() { close(fd_); }
  int port() const { return port_; }
  // Every datagram waiting now.
  std::vector<std::string> Drain() {
    std::vector<std::string> out;
    char buf[65536];
    for (;;) {
      const ssize_t n = recv(fd_, buf, sizeof(buf), 0);
      if (n <= 0) break;
      out.emplace_back(buf, static_cast<size_t>(n));
    }
    return out;
  }

 private:
  int fd_ = -1, port_ = 0;
};

bool Contains(const std::string& datagram, const std::string& text) { return datagram.find(text) != std::string::npos; }

void MapSyntheticTake(Session& s) {
  ASSERT_TRUE(s.Wait(s.LoadMesh(DefaultFacePath())));
  ASSERT_TRUE(s.Wait(s.LoadTake("synth")));
  ASSERT_TRUE(s.Wait(s.Suggest()));
  s.AcceptAllPairs();
  ASSERT_TRUE(s.FitRbf().converged);
  ASSERT_TRUE(s.mapping().Ready());
}

// Runs the take at `speed` until the run ends, collecting the datagrams.
std::vector<std::string> RunAndReceive(Session& s, UdpReceiver& rx, double speed) {
  RunOptions options;
  options.speed = speed;
  EXPECT_TRUE(s.StartRun(options).ok);
  std::vector<std::string> got;
  const auto give_up = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (s.run().Active() && std::chrono::steady_clock::now() < give_up) {
    s.Poll();
    for (auto& d : rx.Drain()) got.push_back(std::move(d));
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(50));
  for (auto& d : rx.Drain()) got.push_back(std::move(d));
  return got;
}

TEST(SessionStreaming, AReplayedTakeArrivesAsOneVmcBundlePerPerformedFrame) {
  Session s;
  MapSyntheticTake(s);
  UdpReceiver rx;
  StreamRequest request;
  request.port = rx.port();
  const Status started = s.StartStream(request);
  ASSERT_TRUE(started.ok) << started.message;
  EXPECT_TRUE(s.streaming().on());
  EXPECT_TRUE(s.streaming().error.empty());

  const std::vector<std::string> got = RunAndReceive(s, rx, 4.0);
  ASSERT_FALSE(got.empty());
  const auto& rec = *s.recording().recording;
  // Every frame the run performed (and recorded) left as one bundle; UDP on the loopback loses none.
  EXPECT_EQ(static_cast<int64_t>(got.size()), rec.frame_count());
  EXPECT_EQ(s.streaming().stats.frames_sent, rec.frame_count());
  EXPECT_EQ(s.streaming().stats.send_errors, 0);
  EXPECT_GT(rec.frame_count(), 10);
  for (const std::string& d : got) {
    EXPECT_EQ(d.compare(0, 8, std::string("#bundle\0", 8)), 0);
    EXPECT_TRUE(Contains(d, "/VMC/Ext/Blend/Val"));
    EXPECT_TRUE(Contains(d, "/VMC/Ext/Blend/Apply"));
    EXPECT_TRUE(Contains(d, "/VMC/Ext/Bone/Pos"));
    EXPECT_TRUE(Contains(d, "jawOpen"));
  }
  const stream::StreamStats& st = s.streaming().stats;
  EXPECT_TRUE(std::isfinite(st.latency_median_ms));
  EXPECT_GE(st.latency_p95_ms, st.latency_median_ms);
  EXPECT_GE(st.latency_median_ms, 0.0);

  s.StopStream();
  EXPECT_FALSE(s.streaming().on());
  // A run after Stop sends nothing.
  const std::vector<std::string> after = RunAndReceive(s, rx, 8.0);
  EXPECT_TRUE(after.empty());
}

TEST(SessionStreaming, TheFacecapFormatCarriesMusclesJawHeadAndMarkers) {
  Session s;
  MapSyntheticTake(s);
  UdpReceiver rx;
  StreamRequest request;
  request.port = rx.port();
  request.format = stream::StreamFormat::kFacecap;
  ASSERT_TRUE(s.StartStream(request).ok);
  const std::vector<std::string> got = RunAndReceive(s, rx, 8.0);
  ASSERT_FALSE(got.empty());
  EXPECT_TRUE(Contains(got.back(), "/facecap/frame"));
  EXPECT_TRUE(Contains(got.back(), "/facecap/jaw"));
  EXPECT_TRUE(Contains(got.back(), "/facecap/head"));
  EXPECT_TRUE(Contains(got.back(), "/facecap/muscle/"));
  EXPECT_TRUE(Contains(got.back(), "/facecap/marker/" + s.mapping().names.front()));
  EXPECT_FALSE(Contains(got.back(), "/VMC/"));
}

TEST(SessionStreaming, ABadHostOrPortFailsWithTheMessageAndDisturbsNothing) {
  Session s;
  MapSyntheticTake(s);
  UdpReceiver rx;
  StreamRequest good;
  good.port = rx.port();
  ASSERT_TRUE(s.StartStream(good).ok);
  const int mapping_revision = s.mapping().revision;

  StreamRequest bad;
  bad.host = "no-such-host.invalid";
  bad.port = 9000;
  const Status st = s.StartStream(bad);
  EXPECT_FALSE(st.ok);
  EXPECT_NE(st.message.find("no-such-host.invalid"), std::string::npos) << st.message;
  EXPECT_EQ(s.streaming().error, st.message);
  // The stream already open is kept, and the project is as it was.
  ASSERT_TRUE(s.streaming().on());
  EXPECT_EQ(s.streaming().url.port, rx.port());
  EXPECT_EQ(s.mapping().revision, mapping_revision);
  EXPECT_TRUE(s.mapping().Ready());

  StreamRequest no_port = good;
  no_port.port = 0;
  EXPECT_FALSE(s.StartStream(no_port).ok);
  StreamRequest too_big = good;
  too_big.port = 70000;
  const Status big = s.StartStream(too_big);
  EXPECT_FALSE(big.ok);
  EXPECT_NE(big.message.find("70000"), std::string::npos);
  StreamRequest empty = good;
  empty.host.clear();
  EXPECT_FALSE(s.StartStream(empty).ok);
  EXPECT_TRUE(s.streaming().on());

  // Still streams after the refusals.
  EXPECT_FALSE(RunAndReceive(s, rx, 8.0).empty());
}

TEST(SessionStreaming, StopWithNoStreamIsHarmless) {
  Session s;
  s.StopStream();
  EXPECT_FALSE(s.streaming().on());
  EXPECT_EQ(s.streaming().revision, 0);
}

}  // namespace
}  // namespace facecap::session
