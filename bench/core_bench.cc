// Core benchmarks: loading the default face (OpenMesh + facecap's validation) and picking a vertex
// by ray casting. Run: build/core_bench --benchmark_repetitions=5 --benchmark_report_aggregates_only
#include <benchmark/benchmark.h>

#include "facecap/core/assets.h"
#include "facecap/core/mesh_io.h"
#include "facecap/core/pick.h"

namespace {

const std::string kFace = facecap::AssetPath("faces/default_face.obj");

void BM_LoadDefaultFace(benchmark::State& state) {
  for (auto _ : state) benchmark::DoNotOptimize(facecap::LoadMesh(kFace));
}
BENCHMARK(BM_LoadDefaultFace)->Unit(benchmark::kMillisecond);

// A click in the viewport: one ray from the front through the face, against every triangle.
void BM_PickVertex(benchmark::State& state) {
  const facecap::Mesh mesh = facecap::LoadMesh(kFace);
  const Eigen::Vector3f origin(10.f, 20.f, 600.f), direction(0.f, 0.f, -1.f);
  for (auto _ : state)
    benchmark::DoNotOptimize(facecap::PickVertex(mesh.positions_mm, mesh.triangles, origin, direction));
}
BENCHMARK(BM_PickVertex)->Unit(benchmark::kMicrosecond);

void BM_VertexNormals(benchmark::State& state) {
  const facecap::Mesh mesh = facecap::LoadMesh(kFace);
  std::vector<Eigen::Vector3f> normals;
  for (auto _ : state) {
    facecap::ComputeVertexNormals(mesh.positions_mm, mesh.triangles, &normals);
    benchmark::DoNotOptimize(normals.data());
  }
}
BENCHMARK(BM_VertexNormals)->Unit(benchmark::kMicrosecond);

}  // namespace
