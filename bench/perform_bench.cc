// perform benchmarks (docs/perform.md): RBF fit and per-frame map; muscle IK per frame for both
// solvers (time, and iterations to the same residual); the whole per-frame pipeline from a decoded
// stereo pair to a deformed mesh (track -> map -> IK -> deform), with each stage's share.
#include <benchmark/benchmark.h>

#include <Eigen/Geometry>
#include <chrono>
#include <memory>
#include <random>

#include "facecap/capture/marker_layout.h"
#include "facecap/capture/synthetic_subject.h"
#include "facecap/core/assets.h"
#include "facecap/core/mesh_io.h"
#include "facecap/face/expressions.h"
#include "facecap/perform/face_loading.h"
#include "facecap/perform/layout_on_mesh.h"
#include "facecap/perform/performance_pipeline.h"
#include "facecap/perform/rbf.h"
#include "facecap/tracking/marker_tracker.h"

namespace facecap::perform {
namespace {

using Clock = std::chrono::steady_clock;
double MsSince(Clock::time_point t0) { return std::chrono::duration<double, std::milli>(Clock::now() - t0).count(); }

std::vector<Eigen::Vector3d> RandomPoints(int n, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-70, 70);
  std::vector<Eigen::Vector3d> p;
  for (int i = 0; i < n; ++i) p.emplace_back(u(rng), u(rng), 0.5 * u(rng));
  return p;
}

std::vector<Eigen::Vector3d> Warped(const std::vector<Eigen::Vector3d>& p) {
  std::vector<Eigen::Vector3d> q;
  for (const auto& x : p) q.push_back(1.05 * x + Eigen::Vector3d(2, -3, 0.02 * x.squaredNorm() / 70));
  return q;
}

void BM_RbfFit(benchmark::State& state) {
  const auto src = RandomPoints(static_cast<int>(state.range(0)), 1);
  const auto dst = Warped(src);
  for (auto _ : state) benchmark::DoNotOptimize(FitRbf(src, dst));
}
BENCHMARK(BM_RbfFit)->Arg(12)->Arg(100)->Unit(benchmark::kMicrosecond);

void BM_RbfMapFrame(benchmark::State& state) {  // one frame: the 12 markers
  const auto src = RandomPoints(12, 2);
  const Rbf3d rbf = FitRbf(src, Warped(src));
  const auto frame = RandomPoints(12, 3);
  std::vector<Eigen::Vector3d> out;
  for (auto _ : state) {
    rbf.Map(frame, &out);
    benchmark::DoNotOptimize(out.data());
  }
}
BENCHMARK(BM_RbfMapFrame)->Unit(benchmark::kMicrosecond);

// The default face, the default 12 markers, a frame of a known expression.
struct FaceScene {
  std::unique_ptr<face::FaceModel> model;
  std::vector<int> markers;
  std::vector<double> truth;
  static const FaceScene& Get() {
    static FaceScene s = [] {
      FaceScene s;
      s.model = LoadFaceModel();
      auto specs = LoadMarkerLayout(DefaultLayoutPath());
      SnapMarkersToMesh(s.model->rest(), &specs);
      for (const auto& m : specs) s.markers.push_back(m.vertex);
      const auto expressions = face::LoadExpressions(facecap::AssetPath("expressions/universal.json"));
      s.truth = face::ExpressionDofs(s.model->rig(), face::FindExpression(expressions, "joy"), 0.7);
      return s;
    }();
    return s;
  }
};

// IK from the rest pose to one expression (a cold start: the hardest single frame).
void BM_IkFrame(benchmark::State& state) {
  const FaceScene& s = FaceScene::Get();
  const FaceIkModel model(*s.model);
  IkProblem p;
  p.vertices = s.markers;
  model.DeformVertices(ToEigen(s.truth), p.vertices, &p.targets_mm);
  IkOptions o;
  o.solver = state.range(0) ? IkSolverKind::kDampedLeastSquares : IkSolverKind::kJacobianTranspose;
  // Both solvers stop at the JT's residual after its iterations, so times compare equal work.
  IkOptions jt = o;
  jt.solver = IkSolverKind::kJacobianTranspose;
  jt.jt_max_iterations = 500;
  Eigen::VectorXd xj = model.RestDofs();
  const double jt_residual = SolveMuscleIk(model, p, jt, &xj).rms_residual_mm;
  o.target_rms_mm = jt_residual;
  o.jt_max_iterations = 500;
  IkSummary last;
  for (auto _ : state) {
    Eigen::VectorXd x = model.RestDofs();
    last = SolveMuscleIk(model, p, o, &x);
    benchmark::DoNotOptimize(x.data());
  }
  state.counters["iterations"] = last.iterations;
  state.counters["residual_mm"] = last.rms_residual_mm;
  state.SetLabel(IkSolverName(o.solver));
}
BENCHMARK(BM_IkFrame)->Arg(0)->Arg(1)->ArgName("dls")->Unit(benchmark::kMicrosecond);

// 60 frames of a smooth performance: the true contractions eased in and out (a cosine).
std::vector<IkProblem> WarmFrames(const FaceScene& s, const FaceIkModel& model) {
  std::vector<IkProblem> frames(60);
  for (int f = 0; f < 60; ++f) {
    const double w = 0.5 - 0.5 * std::cos(2 * M_PI * f / 60.0);
    std::vector<double> d = s.truth;
    for (double& v : d) v *= w;
    frames[f].vertices = s.markers;
    model.DeformVertices(ToEigen(d), s.markers, &frames[f].targets_mm);
  }
  return frames;
}

// IK warm-started from the previous frame of a smooth performance (the live case), DLS.
void BM_IkWarmFrame(benchmark::State& state) {
  const FaceScene& s = FaceScene::Get();
  const FaceIkModel model(*s.model);
  MuscleIk ik(model, {});
  const std::vector<IkProblem> frames = WarmFrames(s, model);
  size_t f = 0;
  double iterations = 0;
  int64_t n = 0;
  for (auto _ : state) {
    iterations += ik.Solve(frames[f++ % frames.size()]).iterations;
    ++n;
  }
  state.counters["iterations"] = iterations / std::max<int64_t>(n, 1);
}
BENCHMARK(BM_IkWarmFrame)->Unit(benchmark::kMicrosecond);

// The same warm frames with the head frame off by 2.6 deg and 1.9 mm (a tracker's head pose with a
// sliding anchor): the fixed-frame solve leaves > 0.3 mm, so the DLS refines the frame too
// (arg 1; arg 0: refinement off, for the cost of the second solve).
void BM_IkMisframedWarmFrame(benchmark::State& state) {
  const FaceScene& s = FaceScene::Get();
  const FaceIkModel model(*s.model);
  IkOptions options;
  options.refine_head_frame = state.range(0) != 0;
  MuscleIk ik(model, options);
  const Eigen::Matrix3d R =
      Eigen::AngleAxisd(0.0458, Eigen::Vector3d(0.87, -0.44, 0.22).normalized()).toRotationMatrix();
  const Eigen::Vector3d shift(1.0, -1.5, 0.5);
  std::vector<IkProblem> frames = WarmFrames(s, model);
  for (IkProblem& frame : frames) {  // turn and shift each frame's targets about their centre
    Eigen::Vector3d c = Eigen::Vector3d::Zero();
    for (const auto& g : frame.targets_mm) c += g;
    c /= static_cast<double>(frame.targets_mm.size());
    for (auto& g : frame.targets_mm) g = c + R * (g - c) + shift;
  }
  size_t f = 0;
  double iterations = 0, rms = 0;
  int64_t n = 0;
  for (auto _ : state) {
    const IkSummary sum = ik.Solve(frames[f++ % frames.size()]);
    iterations += sum.iterations;
    rms += sum.rms_residual_mm;
    ++n;
  }
  state.counters["iterations"] = iterations / std::max<int64_t>(n, 1);
  state.counters["residual_mm"] = rms / std::max<int64_t>(n, 1);
}
BENCHMARK(BM_IkMisframedWarmFrame)->Arg(0)->Arg(1)->ArgName("refine")->Unit(benchmark::kMicrosecond);

// The whole per-frame pipeline from a decoded stereo pair to a deformed mesh, on the synthetic
// subject (true rig; the tracker initialised and the neutral captured beforehand).
// The per-frame pipeline from a rendered stereo pair; `plate_share` the corrective layer's thin-plate
// share of the untrusted motion (issue 12 session 7; 0 = session 6's layer).
void PipelineFromStereoPair(benchmark::State& state, double plate_share) {
  const FaceScene& s = FaceScene::Get();
  auto specs = LoadMarkerLayout(DefaultLayoutPath());
  SnapMarkersToMesh(s.model->rest(), &specs);
  const face::FaceModel* model = s.model.get();
  const std::vector<double> truth = s.truth;
  const int neutral = 6, perf = 30;
  DeformationFn deformation = [model, truth, neutral](int64_t frame, double) {
    Deformation d;
    const double w = frame < neutral ? 0.0 : 0.5 - 0.5 * std::cos(M_PI * (frame - neutral) / 15.0);
    d.contractions = truth;
    for (double& v : d.contractions) v *= w;
    model->DeformGeometric(d.contractions, &d.positions_mm);
    return d;
  };
  HeadMotionFn still = [](int64_t, double) { return Rigid3d{}; };
  const SyntheticSubject subject(s.model->rest(), specs, {}, still, deformation);
  std::vector<StereoFrame> frames;
  for (int i = 0; i < neutral + perf; ++i) frames.push_back(subject.Render(i).frame);
  const MarkerLayout layout = LoadDefaultTrackingLayout();
  TrackerOptions topt;
  topt.neutral_frames = neutral;
  MarkerTracker tracker(subject.rig(), layout, ColourPredicate::LoadPresetOrFile("blue"), topt);
  for (int i = 0; i < neutral; ++i) tracker.Process(frames[i]);
  const auto neutral_in_head = tracker.neutral().neutral_in_head();
  const auto suggestion =
      SuggestFromLayout(layout, layout.Names(), neutral_in_head, s.model->rest(), s.model->rest(), true);
  const Rbf3d rbf = FitMarkerToMeshRbf(neutral_in_head, suggestion.correspondences, s.model->rest().positions_mm);
  PipelineOptions options;
  options.corrective.plate_share = plate_share;
  PerformancePipeline pipeline(*s.model, suggestion.correspondences, rbf, neutral_in_head, options);
  double trusted_less = 0;
  // Ping-pong through the performance frames so the motion stays continuous for the tracker.
  std::vector<int> order;
  for (int i = neutral; i < neutral + perf; ++i) order.push_back(i);
  for (int i = neutral + perf - 2; i > neutral; --i) order.push_back(i);
  double track_ms = 0, map_ms = 0, ik_ms = 0, deform_ms = 0;
  int64_t n = 0;
  size_t k = 0;
  for (auto _ : state) {
    const auto t0 = Clock::now();
    const TrackedFrame tf = tracker.Process(frames[order[k++ % order.size()]]);
    track_ms += MsSince(t0);
    const PerformedFrame out = pipeline.Process(MarkersInHead(tf), tf.index, tf.time_s);
    map_ms += out.timings.map_ms;
    ik_ms += out.timings.ik_ms;
    deform_ms += out.timings.deform_ms;
    trusted_less += out.muscle_weight < 1.0;
    benchmark::DoNotOptimize(out.positions_mm.data());
    ++n;
  }
  const double total = track_ms + map_ms + ik_ms + deform_ms;
  state.counters["track_ms"] = track_ms / n;
  state.counters["map_ms"] = map_ms / n;
  state.counters["ik_ms"] = ik_ms / n;
  state.counters["deform_ms"] = deform_ms / n;
  state.counters["track_pct"] = 100 * track_ms / total;
  state.counters["ik_pct"] = 100 * ik_ms / total;
  state.counters["deform_pct"] = 100 * deform_ms / total;
  state.counters["gamma_below_1_pct"] = 100 * trusted_less / n;  // frames whose spread runs
}
void BM_PipelineFromStereoPair(benchmark::State& state) {
  PipelineFromStereoPair(state, PipelineOptions{}.corrective.plate_share);
}
BENCHMARK(BM_PipelineFromStereoPair)->Unit(benchmark::kMillisecond)->MinTime(2.0);
void BM_PipelineFromStereoPairSurfaceSpread(benchmark::State& state) { PipelineFromStereoPair(state, 0.0); }
BENCHMARK(BM_PipelineFromStereoPairSurfaceSpread)->Unit(benchmark::kMillisecond)->MinTime(2.0);

}  // namespace
}  // namespace facecap::perform
