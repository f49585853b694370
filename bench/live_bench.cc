// Issue 13's live link and exports: per-frame costs of the ARKit mapping, the character weight
// solve and an OSC bundle send (loopback), and the compact glb of a one-minute take (its size).
#include <benchmark/benchmark.h>

#include <filesystem>
#include <random>

#include "facecap/io/gltf_export.h"
#include "facecap/perform/arkit_channels.h"
#include "facecap/perform/character.h"
#include "facecap/perform/face_loading.h"
#include "facecap/perform/frame_latency.h"
#include "facecap/stream/osc_streamer.h"

namespace {

using namespace facecap;

const face::FaceModel& Model() {
  static const auto m = perform::LoadFaceModel();
  return *m;
}

// 12 vertices spread over the face (stand-ins for the default markers).
std::vector<int> MarkerVertices() {
  std::vector<int> v;
  const int n = Model().rest().VertexCount();
  for (int i = 0; i < 12; ++i) v.push_back((i * 7919) % n);
  return v;
}

std::vector<double> Dofs(double t, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0, 1);
  std::vector<double> d(Model().DofCount());
  for (int k = 0; k < Model().DofCount(); ++k) {
    const double phase = 6.3 * u(rng), speed = 0.5 + 2 * u(rng), amp = u(rng) < 0.6 ? u(rng) : 0.0;
    d[k] =
        Model().DofMin(k) + amp * (0.5 + 0.5 * std::sin(speed * t + phase)) * (Model().DofMax(k) - Model().DofMin(k));
  }
  return d;
}

void BM_ArkitMap(benchmark::State& state) {
  const auto verts = MarkerVertices();
  perform::Correspondences c(std::vector<std::string>{"forehead", "eye_outer_l", "eye_outer_r", "nose_base", "brow_l",
                                                      "brow_r", "cheek_l", "cheek_r", "mouth_l", "mouth_r", "upper_lip",
                                                      "lower_lip"});
  for (int i = 0; i < 12; ++i) c.Set(i, verts[i]);
  const perform::ArkitMapper mapper(Model(), c);
  const auto d = Dofs(1.0, 3);
  std::vector<Eigen::Vector3f> p;
  Model().DeformVertices(d, verts, &p);
  std::vector<Eigen::Vector3d> t;
  for (const auto& x : p) t.push_back(x.cast<double>() + Eigen::Vector3d(0.5, 0, 0));
  const Eigen::VectorXd dofs = Eigen::Map<const Eigen::VectorXd>(d.data(), d.size());
  for (auto _ : state) benchmark::DoNotOptimize(mapper.Map(dofs, t));
}
BENCHMARK(BM_ArkitMap)->Unit(benchmark::kMicrosecond);

void BM_CharacterSolve(benchmark::State& state) {
  static const perform::Character c = perform::BakeArkitCharacter(Model());
  const auto verts = MarkerVertices();
  perform::BlendshapeSolver solver(c, verts);
  std::vector<double> w(c.target_names.size(), 0.2);
  const auto p = c.PositionsFor(w);
  std::vector<Eigen::Vector3d> t;
  for (int v : verts) t.push_back(p[v].cast<double>());
  for (auto _ : state) {
    solver.Reset();
    benchmark::DoNotOptimize(solver.Solve(t));
  }
  state.counters["targets"] = static_cast<double>(c.target_names.size());
}
BENCHMARK(BM_CharacterSolve)->Unit(benchmark::kMicrosecond);

void BM_OscSendVmcBundle(benchmark::State& state) {
  stream::OscStreamer streamer(stream::ParseOscUrl("osc://127.0.0.1:39539"), stream::StreamFormat::kVmc);
  stream::StreamFrame f;
  const auto& names = perform::ArkitChannelNames();
  f.blend_names.assign(names.begin(), names.end());
  f.blend_values.assign(names.size(), 0.3);
  f.head.tracked = true;
  for (auto _ : state) {
    f.capture_time_s = perform::SteadyClockNowS();
    streamer.Send(f);
  }
  const auto s = streamer.stats();
  state.counters["latency_median_ms"] = s.latency_median_ms;
  state.counters["bytes_per_bundle"] = static_cast<double>(s.bytes_sent) / std::max<int64_t>(1, s.frames_sent);
}
BENCHMARK(BM_OscSendVmcBundle)->Unit(benchmark::kMicrosecond);

void BM_CompactGlbOneMinute(benchmark::State& state) {
  const int frames = static_cast<int>(state.range(0));
  const bool regenerate = state.range(1) != 0;  // frames made again from their DOFs (issue 13), else spilled
  // 0: the defaults (quantized targets, rest normals, no normal targets); 1: float targets with
  // normal targets (session 4's encoding, folded); 2: quantized with normal targets.
  const int variant = static_cast<int>(state.range(2));
  io::CompactGlbOptions options;
  options.quantize_targets = variant != 1;
  options.write_normal_targets = variant != 0;
  const std::string path = (std::filesystem::temp_directory_path() / "facecap_bench_compact.glb").string();
  io::CompactGlbReport r;
  for (auto _ : state) {
    io::CompactGlbWriter w(path, "face", Model().rest().positions_mm, Model().rest().triangles, options);
    if (regenerate)
      w.RegenerateFramesWith(
          [](int f, std::vector<Eigen::Vector3f>* out) { Model().DeformGeometric(Dofs(f / 30.0, 11), out); });
    std::vector<Eigen::Vector3f> p;
    for (int f = 0; f < frames; ++f) {
      Model().DeformGeometric(Dofs(f / 30.0, 11), &p);
      const Eigen::Quaternionf q(Eigen::AngleAxisf(0.2f * std::sin(f / 30.f), Eigen::Vector3f::UnitY()));
      const Eigen::Vector3f t(f * 0.01f, 0, 0);
      w.AddFrame(f / 30.0, p, &q, &t);
    }
    r = w.Finish();
  }
  state.counters["MB"] = r.bytes / 1e6;
  state.counters["components"] = r.components;
  state.counters["max_error_mm"] = r.max_error_mm;
  state.counters["temp_MB"] = r.temp_bytes / 1e6;
  state.counters["quantized"] = r.quantized;
  state.counters["moving_vertices"] = r.moving_vertices;
  std::filesystem::remove(path);
}
BENCHMARK(BM_CompactGlbOneMinute)
    ->Args({1800, 0, 0})
    ->Args({1800, 1, 0})
    ->Args({1800, 1, 1})
    ->Args({1800, 1, 2})
    ->Unit(benchmark::kSecond)
    ->Iterations(1);

}  // namespace
