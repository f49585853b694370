// Issue 13's live path in the session, end to end: a live synthetic source (15 fps), a marker
// tracker on the session's frame tap, the Perform worker, and each solved frame streamed over OSC
// to a UDP socket on the loopback. Counters: capture -> sent latency (median / p95 / worst over the
// run's packets, ms) and packets per second.
//  - path 0, "live feed": the tracker's thread hands each frame to the worker, which sends it the
//    moment it is solved (the studio's live path now);
//  - path 1, "poll": the results wait for a 15 Hz poll to be published and submitted (the studio's
//    path before: frames moved on the UI thread's poll, as under a software GL at ~15 UI fps).
// Run: build/live_link_bench --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
#include <arpa/inet.h>
#include <benchmark/benchmark.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <chrono>
#include <thread>

#include "../tests/session/live_tracker.h"
#include "facecap/session/session.h"

namespace {

using namespace facecap;

// A UDP socket on a free loopback port that nobody reads (the kernel keeps or drops the datagrams).
struct Sink {
  int fd = socket(AF_INET, SOCK_DGRAM, 0);
  int port = 0;
  Sink() {
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof(a));
    socklen_t len = sizeof(a);
    getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len);
    port = ntohs(a.sin_port);
  }
  ~Sink() { close(fd); }
};

void PollFor(session::Session& s, testing::TapTracker& tracker, double seconds, double poll_hz,
             bool (*done)(session::Session&)) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  while (std::chrono::steady_clock::now() < end) {
    if (auto m = tracker.TakeLatest()) s.PublishTrackedMarkers(std::move(*m));
    s.Poll();
    if (done && done(s)) return;
    std::this_thread::sleep_for(std::chrono::duration<double>(1.0 / poll_hz));
  }
}

void BM_LiveCaptureToSent(benchmark::State& state) {
  const bool feed = state.range(0) == 0;
  stream::StreamStats st;
  for (auto _ : state) {
    session::Session s;
    s.Wait(s.LoadMesh(session::DefaultFacePath()));
    session::SourceRequest source;
    source.seed = 2;
    s.Wait(s.OpenSource(source));
    testing::TapTracker tracker(s, *s.source().truth_rig, 8, feed);
    PollFor(s, tracker, 30, 30, [](session::Session& x) { return x.mapping().source == session::MarkerSource::kLive; });
    s.Wait(s.Suggest());
    s.AcceptAllPairs();
    s.FitRbf();
    Sink sink;
    session::StreamRequest request;
    request.port = sink.port;
    s.StartStream(request);
    s.StartRun({});
    PollFor(s, tracker, 4.0, 15, nullptr);  // 4 s of live frames, a 15 Hz "UI"
    st = s.streaming().link->stats();
    s.StopRun();
    s.StopStream();
  }
  state.counters["latency_median_ms"] = st.latency_median_ms;
  state.counters["latency_p95_ms"] = st.latency_p95_ms;
  state.counters["latency_max_ms"] = st.latency_max_ms;
  state.counters["packets"] = static_cast<double>(st.frames_sent);
}
BENCHMARK(BM_LiveCaptureToSent)->Arg(0)->Arg(1)->Iterations(1)->Unit(benchmark::kSecond)->UseRealTime();

}  // namespace
