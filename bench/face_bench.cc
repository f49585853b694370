// Face animation costs: one geometric frame of the default face, one 60 Hz tissue frame.
#include <benchmark/benchmark.h>

#include <cmath>

#include "facecap/core/assets.h"
#include "facecap/core/mesh_io.h"
#include "facecap/face/expressions.h"
#include "facecap/face/face_model.h"
#include "facecap/face/tissue_model.h"

namespace {

using namespace facecap;
const std::string kAssets = facecap::AssetsDirectory();

const face::FaceModel& Model() {
  static const face::FaceModel model(LoadMesh(kAssets + "/faces/default_face.obj", {MeshUnits::kMillimetres}),
                                     face::LoadMuscleRig(kAssets + "/rigs/default_rig.json"));
  return model;
}
std::vector<double> Joy() {
  const auto expressions = face::LoadExpressions(kAssets + "/expressions/universal.json");
  return face::ExpressionDofs(Model().rig(), face::FindExpression(expressions, "joy"), 1.0);
}

void BM_GeometricFrame(benchmark::State& state) {
  std::vector<double> dofs = Joy();
  dofs[Model().JawDof()] = 0.1;  // jaw open too, so its whole region is rotated
  std::vector<Eigen::Vector3f> positions;
  for (auto _ : state) {
    Model().DeformGeometric(dofs, &positions);
    benchmark::DoNotOptimize(positions.data());
  }
  state.counters["vertices"] = Model().rest().VertexCount();
}
BENCHMARK(BM_GeometricFrame)->Unit(benchmark::kMillisecond);

void BM_DeformTwelveVertices(benchmark::State& state) {
  const std::vector<double> dofs = Joy();
  std::vector<int> ids;
  for (int k = 0; k < 12; ++k) ids.push_back(k * 1400 + 700);
  std::vector<Eigen::Vector3f> out;
  for (auto _ : state) {
    Model().DeformVertices(dofs, ids, &out);
    benchmark::DoNotOptimize(out.data());
  }
}
BENCHMARK(BM_DeformTwelveVertices)->Unit(benchmark::kMicrosecond);

// A live frame: the DOFs change every frame (a performance), so the dynamic integrator runs.
void BM_TissueFrame60Hz(benchmark::State& state) {
  face::TissueModel tissue(Model());
  const std::vector<double> joy = Joy();
  int frame = 0;
  for (auto _ : state) {
    std::vector<double> dofs = joy;
    for (double& d : dofs) d *= 0.8 + 0.2 * std::sin(0.1 * frame);
    ++frame;
    tissue.SetDofs(dofs);
    benchmark::DoNotOptimize(tissue.StepFrame().residual_force);
  }
  state.counters["substeps"] = tissue.SubstepsPerFrame();
  state.counters["nodes"] = tissue.NodeCount();
  state.counters["springs"] = tissue.SpringCount();
}
BENCHMARK(BM_TissueFrame60Hz)->Unit(benchmark::kMillisecond);

// A held frame during the static settle (joy held past settle_after_frames, not yet settled).
void BM_TissueSettleFrame60Hz(benchmark::State& state) {
  face::TissueModel tissue(Model());
  auto restart = [&] {
    tissue.Reset();
    tissue.SetDofs(Joy());
    for (int k = 0; k < face::TissueOptions().settle_after_frames; ++k) tissue.StepFrame();
  };
  restart();
  for (auto _ : state) {
    const face::TissueFrameSummary s = tissue.StepFrame();
    if (s.residual_force < face::TissueOptions().settle_tolerance) {
      state.PauseTiming();
      restart();
      state.ResumeTiming();
    }
  }
}
BENCHMARK(BM_TissueSettleFrame60Hz)->Unit(benchmark::kMillisecond)->Iterations(100);

}  // namespace
