// Capture benchmarks: synthetic stereo frame render time (default scene, 640x480), take write and
// read throughput (frames/s), PNG encode of one stereo frame. Results: docs/capture.md.
#include <benchmark/benchmark.h>

#include <filesystem>

#include "facecap/capture/synthetic_subject.h"
#include "facecap/capture/take_source.h"
#include "facecap/capture/take_writer.h"
#include "facecap/capture/test_head_mesh.h"
#include "facecap/core/assets.h"
#include "facecap/core/mesh_io.h"

namespace facecap {
namespace {

const SyntheticSubject& DefaultScene() {
  static const SyntheticSubject* subject = [] {
    const std::string face = facecap::AssetPath("faces/default_face.obj");
    const std::string markers = facecap::AssetPath("markers/default_12.json");
    Mesh mesh = std::filesystem::exists(face) ? LoadMesh(face, {MeshUnits::kMillimetres}) : MakeTestHead();
    std::vector<MarkerSpec> layout = std::filesystem::exists(face) && std::filesystem::exists(markers)
                                         ? LoadMarkerLayout(markers)
                                         : DefaultMarkerLayoutFor(mesh);
    return new SyntheticSubject(mesh, layout, SyntheticOptions{});
  }();
  return *subject;
}

void BM_SyntheticStereoFrame(benchmark::State& state) {
  const SyntheticSubject& subject = DefaultScene();
  int64_t i = 0;
  for (auto _ : state) benchmark::DoNotOptimize(subject.Render(i++));
  state.counters["triangles"] = subject.mesh().TriangleCount();
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_SyntheticStereoFrame)->Unit(benchmark::kMillisecond);

std::vector<StereoFrame> Frames(int n) {
  std::vector<StereoFrame> frames;
  for (int i = 0; i < n; ++i) frames.push_back(DefaultScene().Render(i).frame);
  return frames;
}

std::string BenchDir(const std::string& name) {
  const std::string dir = (std::filesystem::temp_directory_path() / ("facecap_capture_bench_" + name)).string();
  std::filesystem::remove_all(dir);
  return dir;
}

TakeMetadata Meta() {
  TakeMetadata m;
  m.width_px = 640;
  m.height_px = 480;
  m.rate_hz = 30;
  return m;
}

// Frames/s the background writer sustains (PNG level 1), end to end: Push .. Close.
void BM_TakeWrite(benchmark::State& state) {
  static const std::vector<StereoFrame> frames = Frames(8);
  const int n = 30;
  for (auto _ : state) {
    state.PauseTiming();
    const std::string dir = BenchDir("write");
    TakeWriterOptions options{dir};
    options.block_when_full = true;
    options.png_compression = static_cast<int>(state.range(0));
    TakeWriter writer(options, Meta());
    writer.Open();
    state.ResumeTiming();
    for (int i = 0; i < n; ++i) writer.Push(frames[i % frames.size()]);
    writer.Close();
  }
  state.SetItemsProcessed(state.iterations() * n);
}
BENCHMARK(BM_TakeWrite)->Arg(1)->Arg(6)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_TakeRead(benchmark::State& state) {
  static const std::string dir = [] {
    const std::string d = BenchDir("read");
    TakeWriterOptions options{d};
    options.block_when_full = true;
    TakeWriter writer(options, Meta());
    writer.Open();
    for (const StereoFrame& f : Frames(30)) writer.Push(f);
    writer.Close();
    return d;
  }();
  TakeSource source(dir, {true, PlaybackRate::kAsFastAsPossible});
  source.Open();
  source.Start();
  StereoFrame f;
  for (auto _ : state) benchmark::DoNotOptimize(source.Read(&f));
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_TakeRead)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace facecap
