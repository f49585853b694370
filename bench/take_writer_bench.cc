// Recording throughput (issue 15): stereo pairs/s the take writer sustains on its one writer
// thread (one core), end to end (Push .. Close, files on disk), for today's PNG level 1, for
// PNG level 0 (stored: no deflate search) and for raw BMP frames (png_level -1), all lossless,
// at 640x480 and 1280x720. Frames are the
// synthetic subject with camera-like sensor noise (sigma 2), which is what makes deflate slow.
// Goal: >= 3x a 30 Hz camera (90 pairs/s at 640x480, 30 at 1280x720). Results: docs/benchmarks.md.
#include <benchmark/benchmark.h>
#include <time.h>

#include <chrono>
#include <filesystem>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <thread>

#include "facecap/capture/capture_session.h"
#include "facecap/capture/clocked_source.h"
#include "facecap/capture/synthetic_subject.h"
#include "facecap/capture/take_writer.h"
#include "facecap/capture/test_head_mesh.h"
#include "facecap/core/assets.h"
#include "facecap/core/mesh_io.h"
#include "facecap/tracking/colour_presets.h"
#include "facecap/tracking/live_tracker.h"
#include "facecap/tracking/marker_layout.h"

namespace facecap {
namespace {

std::vector<StereoFrame> NoisyFrames(int width, int height) {
  const std::string face = AssetPath("faces/default_face.obj");
  const std::string markers = AssetPath("markers/default_12.json");
  Mesh mesh = std::filesystem::exists(face) ? LoadMesh(face, {MeshUnits::kMillimetres}) : MakeTestHead();
  const std::vector<MarkerSpec> layout =
      std::filesystem::exists(markers) ? LoadMarkerLayout(markers) : DefaultMarkerLayoutFor(mesh);
  const SyntheticSubject subject(mesh, layout, SyntheticOptions{});
  cv::RNG rng(7);
  std::vector<StereoFrame> frames;
  for (int i = 0; i < 6; ++i) {
    StereoFrame f = subject.Render(i).frame;
    for (cv::Mat* m : {&f.left, &f.right}) {
      if (m->cols != width) cv::resize(*m, *m, cv::Size(width, height), 0, 0, cv::INTER_LINEAR);
      cv::Mat noise(m->size(), CV_16SC3);
      rng.fill(noise, cv::RNG::NORMAL, 0, 2);
      cv::Mat wide;
      m->convertTo(wide, CV_16SC3);
      cv::Mat(wide + noise).convertTo(*m, CV_8UC3);
    }
    frames.push_back(f);
  }
  return frames;
}

double ProcessCpuSeconds() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return t.tv_sec + 1e-9 * t.tv_nsec;
}

// Args: width, height, PNG level.
void BM_TakeWriterPairs(benchmark::State& state) {
  const int width = static_cast<int>(state.range(0)), height = static_cast<int>(state.range(1));
  const std::vector<StereoFrame> frames = NoisyFrames(width, height);
  const int n = 60;
  double cpu_s = 0;
  int64_t bytes = 0;
  for (auto _ : state) {
    state.PauseTiming();
    const std::string dir = (std::filesystem::temp_directory_path() / "facecap_take_writer_bench").string();
    std::filesystem::remove_all(dir);
    TakeWriterOptions options{dir};
    options.block_when_full = true;
    // png_level -1: raw BMP frames.
    if (state.range(2) < 0)
      options.image_format = "bmp";
    else
      options.png_compression = static_cast<int>(state.range(2));
    TakeMetadata meta;
    meta.width_px = width;
    meta.height_px = height;
    meta.rate_hz = 30;
    TakeWriter writer(options, meta);
    writer.Open();
    const double cpu0 = ProcessCpuSeconds();
    state.ResumeTiming();
    for (int i = 0; i < n; ++i) writer.Push(frames[i % frames.size()]);
    const TakeWriterStats stats = writer.Close();
    state.PauseTiming();
    cpu_s += ProcessCpuSeconds() - cpu0;
    bytes += stats.bytes_written;
    std::filesystem::remove_all(dir);
    state.ResumeTiming();
  }
  const double pairs = static_cast<double>(state.iterations()) * n;
  state.counters["pairs_per_s"] = benchmark::Counter(pairs, benchmark::Counter::kIsRate);
  state.counters["cpu_ms_per_pair"] = 1e3 * cpu_s / pairs;
  state.counters["MB_per_pair"] = bytes / pairs / 1e6;
}
BENCHMARK(BM_TakeWriterPairs)
    ->ArgNames({"width", "height", "png_level"})
    ->Args({640, 480, 1})
    ->Args({640, 480, 0})
    ->Args({640, 480, -1})
    ->Args({1280, 720, 1})
    ->Args({1280, 720, 0})
    ->Args({1280, 720, -1})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

// The live path of issue 15 end to end: a wall clock at `rate` Hz (ClockedSource, the cameras'
// hand-over) -> CaptureSession -> TakeWriter (raw BMP, 32-frame queue, never blocking) and a
// LiveTracker (own thread, 32-frame queue) on every frame, for 3 s of 640x480 synthetic-subject
// frames. Counters: frames lost anywhere (paired, recorded, tracked), the process's CPU per frame,
// the tracker's mean Process time. 30 Hz is a webcam; 60 and 90 Hz show the margin.
void BM_LiveRecordingWithTracking(benchmark::State& state) {
  const double rate_hz = static_cast<double>(state.range(0));
  const std::vector<StereoFrame> frames = NoisyFrames(640, 480);
  const std::string face = AssetPath("faces/default_face.obj");
  const std::string markers = AssetPath("markers/default_12.json");
  const SyntheticSubject subject(LoadMesh(face, {MeshUnits::kMillimetres}), LoadMarkerLayout(markers));
  const MarkerLayout layout = LoadTrackingLayout(markers);
  const ColourPredicate blue = TrainPresetPredicate(StickerColour::kBlue);
  const int64_t n = static_cast<int64_t>(3 * rate_hz);
  double cpu_s = 0, process_ms = 0;
  int64_t lost = 0, sent = 0, unpaired = 0, unwritten = 0, untracked = 0;
  double late_s = 0;  // the clock thread's worst lateness: the process itself starved
  for (auto _ : state) {
    state.PauseTiming();
    const std::string dir = (std::filesystem::temp_directory_path() / "facecap_live_recording_bench").string();
    std::filesystem::remove_all(dir);
    ClockedSourceOptions clock;
    clock.rate_hz = rate_hz;
    clock.frame_limit = n;
    auto owned = std::make_unique<ClockedSource>(frames, clock);
    ClockedSource* source = owned.get();
    CaptureSession session(std::move(owned));
    LiveTracker tracker(std::make_unique<MarkerTracker>(subject.rig(), layout, blue), 32);
    session.set_frame_callback([&](const StereoFrame& f) { tracker.Submit(f.Clone()); });
    TakeWriterOptions options{dir};
    options.image_format = "bmp";
    options.queue_capacity = 32;
    session.RecordFromStart(options);
    const double cpu0 = ProcessCpuSeconds();
    state.ResumeTiming();
    session.Start();
    for (;;) {
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
      const SessionState s = session.Stats().state;
      if (s != SessionState::kOpening && s != SessionState::kRunning) break;
    }
    const TakeWriterStats written = session.StopRecording();
    session.Stop();
    const LiveTrackerStats tracked = tracker.Finish();
    state.PauseTiming();
    cpu_s += ProcessCpuSeconds() - cpu0;
    const SessionStats stats = session.Stats();
    sent += source->produced();
    lost += (source->produced() - written.frames_written) + (source->produced() - tracked.tracked);
    unpaired += stats.source_dropped / 2;
    unwritten += written.frames_dropped;
    untracked += tracked.dropped;
    late_s = std::max(late_s, source->max_late_s());
    process_ms += tracked.mean_process_ms;
    std::filesystem::remove_all(dir);
    state.ResumeTiming();
    benchmark::DoNotOptimize(stats);
  }
  const double runs = static_cast<double>(state.iterations());
  state.counters["frames_lost"] = static_cast<double>(lost) / runs;
  state.counters["lost_source"] = static_cast<double>(unpaired) / runs;   // pairs not read in time
  state.counters["lost_writer"] = static_cast<double>(unwritten) / runs;  // the writer's queue was full
  state.counters["lost_tracker"] = static_cast<double>(untracked) / runs;
  state.counters["frames_sent"] = static_cast<double>(sent) / runs;
  state.counters["cpu_ms_per_frame"] = 1e3 * cpu_s / static_cast<double>(sent);
  state.counters["track_ms"] = process_ms / runs;
  state.counters["clock_late_ms"] = 1e3 * late_s;
}
BENCHMARK(BM_LiveRecordingWithTracking)
    ->ArgNames({"rate_hz"})
    ->Arg(30)
    ->Arg(60)
    ->Arg(90)
    ->Iterations(1)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

}  // namespace
}  // namespace facecap
