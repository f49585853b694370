// `facecap record`: records a take from a live or file source through the session (OpenSource
// with `record_from_start`, then StopRecording: the source and writer the studio's Capture step
// records with), printing fps, drops and skew once a second.
#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <iostream>
#include <thread>

#include "app/command.h"
#include "facecap/capture/capture_session.h"
#include "facecap/core/error.h"
#include "facecap/session/session.h"

namespace facecap::app {
namespace {

const char* kUsage =
    "facecap record --source SPEC --out DIR [--seconds S] [--width W --height H --rate HZ]\n"
    "  SPEC: uvc:L,R (V4L2 device numbers) | dc1394[:GUIDL,GUIDR] | files:L,R (videos or image\n"
    "        patterns like left/%04d.png or 'left/*.png') | take:DIR | synth[:SEED] (the virtual\n"
    "        subject, 300 frames, its true rig in take.json)\n"
    "  Records until S seconds have passed (default: until the source ends or Ctrl-C).\n"
    "  Live sources never block: a full writer queue drops frames, which are counted.\n"
    "  --format bmp|png    frame files: raw BMP (lossless, fastest; the default for cameras) or PNG\n"
    "                      (lossless, ~half the disk; the default for files and takes)\n";

std::atomic<bool> g_interrupted{false};
void OnSigint(int) { g_interrupted = true; }

int Run(const std::vector<std::string>& argv) {
  Args args(argv, {"source", "out", "seconds", "width", "height", "rate", "format"}, {});
  const std::string spec = args.Require("source");
  const std::string out = args.Require("out");
  const double seconds = args.GetDouble("seconds", 0.0, 0.0, 7 * 86400.0);
  if (seconds < 0) throw Error("--seconds must be >= 0");
  session::SourceRequest request = session::ParseSourceRequest(spec);
  request.width_px = args.GetInt("width", request.width_px, 16, 16384);
  request.height_px = args.GetInt("height", request.height_px, 16, 16384);
  request.rate_hz = args.GetDouble("rate", request.rate_hz, 0.01, 10000.0);
  request.loop = false;           // a finite source is recorded once, to its end
  request.recorded_rate = false;  // as fast as the writer takes it
  const bool live = request.choice == session::SourceChoice::kDevices;

  TakeWriterOptions writer_options{out};
  writer_options.block_when_full = !live;  // files can wait for the disk; cameras cannot
  writer_options.queue_capacity = 32;
  // Cameras get raw BMP frames (lossless, no encoding: 3x a camera's rate on one core, issue 15).
  writer_options.image_format = args.Get("format", live ? "bmp" : "png");
  if (writer_options.image_format != "png" && writer_options.image_format != "bmp")
    throw Error("--format must be png or bmp, not '" + writer_options.image_format + "'");
  request.record_from_start = writer_options;
  session::Session session;
  session.log().SetEcho(false);  // the command prints its own messages
  session.WaitOrThrow(session.OpenSource(request));
  CaptureSession& capture = *session.capture();
  while (capture.Stats().state == SessionState::kOpening) std::this_thread::sleep_for(std::chrono::milliseconds(5));
  SessionStats stats = capture.Stats();
  if (stats.state == SessionState::kError) throw Error("source " + spec + ": " + stats.message);
  g_interrupted = false;
  const auto previous = std::signal(SIGINT, OnSigint);
  const auto t0 = std::chrono::steady_clock::now();
  auto last_print = t0;
  for (;;) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    stats = capture.Stats();
    const auto now = std::chrono::steady_clock::now();
    const double elapsed = std::chrono::duration<double>(now - t0).count();
    if (now - last_print >= std::chrono::seconds(1)) {
      last_print = now;
      std::printf("%6.1f s  %5.1f fps  frames %lld  source drops %lld  writer drops %lld  skew %.2f ms\n", elapsed,
                  stats.fps, static_cast<long long>(stats.writer.frames_written),
                  static_cast<long long>(stats.source_dropped), static_cast<long long>(stats.writer.frames_dropped),
                  stats.skew_ms);
      std::fflush(stdout);
    }
    if (stats.state != SessionState::kRunning || stats.writer.failed || g_interrupted) break;
    if (seconds > 0 && elapsed >= seconds) break;
  }
  const TakeWriterStats written = session.StopRecording();
  capture.Stop();
  std::signal(SIGINT, previous);
  stats = capture.Stats();
  std::cout << "recorded " << written.frames_written << " frames to " << out << " (" << written.frames_dropped
            << " dropped by the writer, " << stats.source_dropped << " unpaired by the source, max |skew| "
            << stats.max_abs_skew_ms << " ms)\n";
  if (written.failed) {
    std::cerr << "error: " << written.error << "\n";
    return 1;
  }
  if (stats.state == SessionState::kError) {
    std::cerr << "error: source " << spec << ": " << stats.message << " (frames recorded so far are kept)\n";
    return 1;
  }
  return 0;
}

FACECAP_COMMAND({"record", "record a stereo take from cameras or files", kUsage, Run});

}  // namespace
}  // namespace facecap::app
