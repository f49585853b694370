#include "facecap/perform/expression_evaluation.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>

#include "facecap/core/assets.h"
#include "facecap/core/error.h"
#include "facecap/core/mesh_io.h"
#include "facecap/face/default_rig.h"
#include "facecap/face/expressions.h"
#include "facecap/face/landmarks.h"
#include "facecap/perform/face_loading.h"

namespace facecap::perform {
namespace {

const Mesh& DefaultFaceMesh() {
  static const Mesh m = LoadMesh(DefaultFaceMeshPath(), {MeshUnits::kMillimetres});
  return m;
}

// An expression the evaluator's own rig makes (known truth on the default face).
ExpressionShape RigShape(const face::FaceModel& model, const std::string& expression, double intensity) {
  const auto expressions =
      face::LoadExpressions(std::string(FACECAP_SOURCE_DIR) + "/assets/expressions/universal.json");
  ExpressionShape s;
  s.name = expression;
  model.DeformGeometric(face::ExpressionDofs(model.rig(), face::FindExpression(expressions, expression), intensity),
                        &s.positions_mm);
  return s;
}

TEST(ExpressionEvaluation, TheRigsOwnExpressionsAreExplained) {
  ExpressionEvaluator evaluator(DefaultFaceMesh());
  ASSERT_EQ(evaluator.marker_vertices().size(), 12u);
  for (const char* name : {"joy", "surprise", "anger"}) {
    for (double intensity : {0.4, 0.8}) {
      const ExpressionShape shape = RigShape(evaluator.face(), name, intensity);
      const ExpressionScore s = evaluator.Evaluate(shape);
      // The sums agree with a direct recomputation over the solved mesh.
      double disp = 0, err = 0;
      int count = 0;
      for (int v = 0; v < DefaultFaceMesh().VertexCount(); ++v) {
        const Eigen::Vector3f d = shape.positions_mm[v] - DefaultFaceMesh().positions_mm[v];
        if (!(d.norm() > 0.5f)) continue;
        ++count;
        disp += d.cast<double>().squaredNorm();
        err += (evaluator.last_solved()[v] - shape.positions_mm[v]).cast<double>().squaredNorm();
      }
      EXPECT_EQ(s.all.vertices, count);
      EXPECT_NEAR(s.all.Explained(), 1.0 - err / disp, 1e-9);
      // anger at 0.8: 0.83 with session 4's layer, 0.75 with the muscles' trust (its q lies above 0.2:
      // the effort prior leaves part of it unexplained, docs/benchmarks.md issue 12 session 5).
      EXPECT_GT(s.all.Explained(), 0.7) << name << " at " << intensity;
      std::printf("%s at %.1f: explained %.3f\n", name, intensity, s.all.Explained());
      EXPECT_LT(s.final_rms_mm, 0.05) << name;  // the corrective layer passes through the markers
      int region_vertices = 0;
      for (const auto& r : s.regions) region_vertices += r.vertices;
      EXPECT_EQ(region_vertices, count);
    }
  }
}

TEST(ExpressionEvaluation, NeutralAndBadInput) {
  ExpressionEvaluator evaluator(DefaultFaceMesh());
  const ExpressionScore s = evaluator.Evaluate({"neutral", DefaultFaceMesh().positions_mm});
  EXPECT_EQ(s.all.vertices, 0);
  EXPECT_EQ(s.all.Explained(), 1.0);
  EXPECT_NEAR(s.ik_rms_mm, 0.0, 1e-6);
  ExpressionShape short_shape{"short", std::vector<Eigen::Vector3f>(10)};
  EXPECT_THROW(evaluator.Evaluate(short_shape), Error);
  ExpressionShape nan_shape{"nan", DefaultFaceMesh().positions_mm};
  nan_shape.positions_mm[5].x() = NAN;
  EXPECT_THROW(evaluator.Evaluate(nan_shape), Error);
  EXPECT_THROW(LoadExpressionSet(DefaultFaceMeshPath(), std::string(FACECAP_TEST_TMP) + "/no_such_folder"), Error);
  EXPECT_THROW(MixExpressions(DefaultFaceMesh(), {&short_shape}, {0.5}), Error);
  EXPECT_THROW(MixExpressions(DefaultFaceMesh(), {&nan_shape}, {0.5, 0.2}), Error);
  EvaluationOptions bad;
  bad.moved_threshold_mm = -1;
  EXPECT_THROW(ExpressionEvaluator(DefaultFaceMesh(), bad), Error);
  EXPECT_THROW(ExpressionEvaluator(Mesh{}), Error);
}

TEST(ExpressionEvaluation, MixIsTheWeightedSumOfDisplacements) {
  const Mesh& m = DefaultFaceMesh();
  ExpressionShape a{"a", m.positions_mm}, b{"b", m.positions_mm};
  for (auto& p : a.positions_mm) p += Eigen::Vector3f(1, 0, 0);
  for (auto& p : b.positions_mm) p += Eigen::Vector3f(0, 2, 0);
  const ExpressionShape mix = MixExpressions(m, {&a, &b}, {0.5, 0.25});
  EXPECT_NEAR((mix.positions_mm[7] - m.positions_mm[7] - Eigen::Vector3f(0.5f, 0.5f, 0)).norm(), 0.f, 1e-5f);
  EXPECT_EQ(mix.name, "0.50 a + 0.25 b");
}

}  // namespace
}  // namespace facecap::perform

namespace facecap::perform {
namespace {

std::string IctNeutral() { return std::string(FACECAP_SHARED_DIR) + "/meshes/ict_neutral.obj"; }
std::string IctFolder() { return std::string(FACECAP_SHARED_DIR) + "/meshes/ict_expressions"; }

const ExpressionSet& Ict() {
  static const ExpressionSet set = LoadExpressionSet(IctNeutral(), IctFolder());
  return set;
}

// Sessions 6-8's default rig (the medial frontalis on a fixed origin 56 mm above the brow), written once
// to the test folder: the rig the earlier sessions' measurements below were made with.
const std::string& Session8RigPath() {
  static const std::string path = [] {
    const Mesh face = LoadMesh(DefaultFaceMeshPath(), {MeshUnits::kMillimetres});
    const face::FaceLandmarks landmarks = face::LoadLandmarks(AssetPath("faces/default_face_landmarks.json"));
    face::DefaultRigOptions fixed_origin;
    fixed_origin.frontalis_on_galea = false;
    std::filesystem::create_directories(FACECAP_TEST_TMP);
    const std::string p = std::string(FACECAP_TEST_TMP) + "/session8_rig.json";
    face::SaveMuscleRig(face::MakeDefaultRig(face, landmarks, fixed_origin), p);
    return p;
  }();
  return path;
}

// The ICT shapes `names` mixed at `weights` (MixExpressions over the neutral).
ExpressionShape IctMix(const std::vector<std::string>& names, const std::vector<double>& weights) {
  std::vector<const ExpressionShape*> shapes;
  for (const std::string& n : names) {
    const auto it = std::find_if(Ict().shapes.begin(), Ict().shapes.end(), [&](const auto& s) { return s.name == n; });
    if (it == Ict().shapes.end()) throw Error("no ICT shape " + n);
    shapes.push_back(&*it);
  }
  return MixExpressions(Ict().neutral, shapes, weights);
}

// The six mixes the tests of sessions 5-9 score: two or three ICT shapes at partial intensities.
using IctMixSpec = std::pair<std::vector<std::string>, std::vector<double>>;
std::vector<IctMixSpec> SixIctMixes() {
  return {{{"browInnerUp_L", "browInnerUp_R"}, {0.7, 0.7}},
          {{"mouthShrugUpper", "mouthUpperUp_L", "browOuterUp_R"}, {0.6, 0.5, 0.4}},
          {{"jawOpen", "mouthSmile_R"}, {0.4, 0.8}},
          {{"mouthPucker", "browInnerUp_R", "cheekPuff_L"}, {0.5, 0.6, 0.3}},
          {{"mouthClose", "jawLeft"}, {0.5, 0.5}},
          {{"mouthRollUpper", "mouthSmile_L", "mouthSmile_R"}, {0.6, 0.3, 0.3}}};
}

TEST(ExpressionEvaluationIct, Report) {
  if (!std::filesystem::exists(IctNeutral()) || !std::filesystem::is_directory(IctFolder()))
    GTEST_SKIP() << IctNeutral() << " or " << IctFolder() << " is not present";
  for (CorrectiveKind kind : {CorrectiveKind::kNone, CorrectiveKind::kSurface}) {
    EvaluationOptions o;
    o.pipeline.corrective.kind = kind;
    if (const char* r = std::getenv("FACECAP_EVAL_RADIUS")) o.pipeline.corrective.radius_mm = std::atof(r);
    if (const char* w = std::getenv("FACECAP_EVAL_EFFORT")) o.pipeline.ik.effort_weight = std::atof(w);
    if (const char* w = std::getenv("FACECAP_EVAL_SMOOTH"))
      o.pipeline.ik.smoothness_weight_underdetermined = std::atof(w);
    if (std::getenv("FACECAP_EVAL_TOFITTED")) o.pipeline.corrective.to_measured_targets = false;
    if (std::getenv("FACECAP_EVAL_NOREFINE")) o.pipeline.ik.refine_head_frame = false;
    if (const char* rig = std::getenv("FACECAP_EVAL_RIG")) o.rig_path = rig;
    if (const char* lay = std::getenv("FACECAP_EVAL_LAYOUT")) o.layout = LoadTrackingLayout(lay);
    ExpressionEvaluator evaluator(Ict().neutral, o);
    std::vector<ExpressionShape> shapes;
    const char* half = std::getenv("FACECAP_EVAL_HALF");  // 0: even-numbered shapes, 1: odd (held-out checks)
    for (size_t i = 0; i < Ict().shapes.size(); ++i)
      if (!half || static_cast<int>(i % 2) == std::atoi(half)) shapes.push_back(Ict().shapes[i]);
    const EvaluationReport report = evaluator.EvaluateAll(shapes);
    std::printf("corrective %s\n%s\n", CorrectiveKindName(kind), report.Markdown().c_str());
    if (std::getenv("FACECAP_EVAL_VERBOSE") && kind == CorrectiveKind::kSurface)
      for (const auto& e : report.expressions) {
        std::printf("%-16s", e.name.c_str());
        for (size_t i = 0; i < e.marker_move_mm.size(); ++i)
          std::printf(" %s %.1f/%.1f", evaluator.marker_names()[i].substr(0, 7).c_str(), e.marker_move_mm[i],
                      e.marker_ik_residual_mm[i]);
        std::printf("\n    dofs:");
        for (int d = 0; d < e.dofs.size(); ++d)
          if (std::abs(e.dofs(d)) > 0.05) std::printf(" %s=%.2f", evaluator.face().DofName(d).c_str(), e.dofs(d));
        std::printf("\n");
      }
  }
}

}  // namespace
}  // namespace facecap::perform

#include "facecap/perform/actor_rig_fit.h"

namespace facecap::perform {
namespace {

// The numbers on ICT's shapes, each on its own and mixes of two or three at partial intensities
// (docs/perform.md, "Real expressions"): measured 0.80 overall with the corrective layer (0.51
// pure muscles; the paper's 17 pure: 0.35), the face through its markers.
TEST(ExpressionEvaluationIct, ShapesAndMixes) {
  if (!std::filesystem::exists(IctNeutral()) || !std::filesystem::is_directory(IctFolder()))
    GTEST_SKIP() << IctNeutral() << " or " << IctFolder() << " is not present";
  EvaluationOptions pure_options;
  pure_options.pipeline.corrective.kind = CorrectiveKind::kNone;
  ExpressionEvaluator corrected(Ict().neutral), pure(Ict().neutral, pure_options);
  const EvaluationReport with = corrected.EvaluateAll(Ict().shapes), without = pure.EvaluateAll(Ict().shapes);
  EXPECT_GT(with.overall.Explained(), 0.70);
  EXPECT_GT(without.overall.Explained(), 0.45);
  EXPECT_LT(with.mean_final_rms_mm, 0.05);  // through the markers
  EXPECT_LT(with.mean_ik_rms_mm, 2.5);      // the smoothness prior leaves more to the corrective layer (2.17 mm)
  EXPECT_LE(with.worse_than_baseline, 8);
  for (size_t i = 0; i < with.expressions.size(); ++i) {
    const auto& e = with.expressions[i];
    EXPECT_GE(e.all.Explained(), without.expressions[i].all.Explained() - 0.05) << e.name;  // (worst: -0.03)
    if (e.max_marker_move_mm >= 10) {
      EXPECT_GT(e.all.Explained(), 0.5) << e.name;
    }
  }
  const std::vector<std::pair<std::vector<std::string>, std::vector<double>>> mixes = {
      {{"jawOpen", "mouthSmile_L"}, {0.5, 0.7}},
      {{"mouthSmile_L", "mouthSmile_R", "browInnerUp_L"}, {0.6, 0.6, 0.8}},
      {{"mouthPucker", "cheekPuff_R"}, {0.7, 0.5}},
      {{"jawLeft", "mouthUpperUp_R", "browOuterUp_L"}, {0.8, 0.5, 0.4}},
      {{"mouthLeft", "jawOpen"}, {0.6, 0.3}}};
  ScoreSums mixed, mixed_pure;
  for (const auto& [names, weights] : mixes) {
    const ExpressionShape mix = IctMix(names, weights);
    const ExpressionScore a = corrected.Evaluate(mix), b = pure.Evaluate(mix);
    std::printf("%-48s explained %.2f (pure muscles %.2f, RBF %.2f), IK %.2f mm, after %.3f mm\n", mix.name.c_str(),
                a.all.Explained(), b.all.Explained(), a.all.BaselineExplained(), a.ik_rms_mm, a.final_rms_mm);
    EXPECT_GT(a.all.Explained(), 0.4) << mix.name;
    EXPECT_LT(a.final_rms_mm, 0.05) << mix.name;
    mixed.Add(a.all);
    mixed_pure.Add(b.all);
  }
  EXPECT_GT(mixed.Explained(), 0.65);
  EXPECT_GT(mixed.Explained(), mixed_pure.Explained());
}

// The surface smoothness prior (surface_prior.h) on ICT: measured 0.80 -> 0.83 overall at 0.3 mm^2,
// mouthShrugUpper 0.54 -> 0.95 (above the thin plate's 0.93), browInnerUp 0.09 -> 0.25.
TEST(ExpressionEvaluationIct, SmoothnessPriorSpreadsSmallShapes) {
  if (!std::filesystem::exists(IctNeutral()) || !std::filesystem::is_directory(IctFolder()))
    GTEST_SKIP() << IctNeutral() << " or " << IctFolder() << " is not present";
  // Measured with session 4's layer (muscles always kept whole, 70 mm) and sessions 6-8's rig (with
  // session 9's medial frontalis the plain IK lifts browInnerUp to 0.70 itself, and the prior then
  // spreads it into a worse mix, 0.63: docs/benchmarks.md, "Issue 12 (session 9)").
  EvaluationOptions plain_options;
  plain_options.rig_path = Session8RigPath();
  plain_options.pipeline.corrective.min_muscle_weight = 1.0;
  plain_options.pipeline.corrective.radius_mm = 70.0;
  EvaluationOptions smooth_options = plain_options;
  smooth_options.pipeline.ik.smoothness_weight_underdetermined = 0.3;
  ExpressionEvaluator plain(Ict().neutral, plain_options), smooth(Ict().neutral, smooth_options);
  const EvaluationReport a = plain.EvaluateAll(Ict().shapes), b = smooth.EvaluateAll(Ict().shapes);
  EXPECT_GT(b.overall.Explained(), a.overall.Explained() + 0.02);
  EXPECT_LT(b.mean_final_rms_mm, 0.05);
  for (size_t i = 0; i < b.expressions.size(); ++i) {
    const auto& e = b.expressions[i];
    if (e.name == "mouthShrugUpper") {
      EXPECT_GT(e.all.Explained(), e.all.BaselineExplained());
    }
    if (e.name.rfind("browInnerUp", 0) == 0) {
      EXPECT_GT(e.all.Explained(), a.expressions[i].all.Explained() + 0.1);
    }
  }
}

// Session 5: the muscles' trust (CorrectiveOptions::MuscleWeight). A frame whose markers the muscles
// explain poorly keeps a share of their displacement and the surface spread carries the rest; chosen
// by leave-one-group-out on ICT (docs/benchmarks.md). Measured: overall 0.80 -> 0.86, worse than the
// thin plate on 6 -> 5 expressions; browInnerUp 0.09 -> 0.51, mouthShrugUpper 0.54 -> 0.88, smile 0.78
// -> 0.86; mixes of two or three at partial intensities 0.80 -> 0.85.
TEST(ExpressionEvaluationIct, MuscleTrustOnShapesAndMixes) {
  if (!std::filesystem::exists(IctNeutral()) || !std::filesystem::is_directory(IctFolder()))
    GTEST_SKIP() << IctNeutral() << " or " << IctFolder() << " is not present";
  // With sessions 6-8's rig (session 9's medial frontalis lets the old layer lift browInnerUp to 0.70
  // itself, where this rule keeps less of it: 0.62; the default's thin-plate share gives 0.71).
  EvaluationOptions old_options;  // session 3/4's layer: muscles + correction always
  old_options.rig_path = Session8RigPath();
  old_options.pipeline.corrective.min_muscle_weight = 1.0;
  old_options.pipeline.corrective.radius_mm = 70.0;
  EvaluationOptions trust_options;  // session 5's rule alone (session 7 adds the thin plate's share)
  trust_options.rig_path = Session8RigPath();
  trust_options.pipeline.corrective.plate_share = 0.0;
  ExpressionEvaluator now(Ict().neutral, trust_options), before(Ict().neutral, old_options);
  const EvaluationReport a = now.EvaluateAll(Ict().shapes), b = before.EvaluateAll(Ict().shapes);
  std::printf("overall %.3f (before %.3f), worse than the thin plate %d (before %d)\n", a.overall.Explained(),
              b.overall.Explained(), a.worse_than_baseline, b.worse_than_baseline);
  EXPECT_GT(a.overall.Explained(), 0.84);
  EXPECT_GT(a.overall.Explained(), b.overall.Explained() + 0.04);
  EXPECT_LE(a.worse_than_baseline, 5);
  EXPECT_LT(a.mean_final_rms_mm, 0.05);  // still through the markers
  for (size_t i = 0; i < a.expressions.size(); ++i) {
    const auto& e = a.expressions[i];
    EXPECT_GE(e.all.Explained(), b.expressions[i].all.Explained() - 0.02) << e.name;
    if (e.max_marker_move_mm >= 2.0 && e.name.rfind("browInnerUp", 0) != 0) {
      EXPECT_GT(e.all.Explained(), 0.5) << e.name;
    }
    if (e.name.rfind("browInnerUp", 0) == 0) {
      EXPECT_GT(e.all.Explained(), 0.45) << e.name;
    }
    if (e.name == "mouthShrugUpper") {
      EXPECT_GT(e.all.Explained(), 0.85);
    }
  }
  const std::vector<IctMixSpec> mixes = SixIctMixes();
  ScoreSums mixed_now, mixed_before;
  for (const auto& [names, weights] : mixes) {
    const ExpressionShape mix = IctMix(names, weights);
    const ExpressionScore x = now.Evaluate(mix), y = before.Evaluate(mix);
    std::printf("%-56s explained %.2f (before %.2f, RBF %.2f), after %.3f mm\n", mix.name.c_str(), x.all.Explained(),
                y.all.Explained(), x.all.BaselineExplained(), x.final_rms_mm);
    EXPECT_LT(x.final_rms_mm, 0.05) << mix.name;
    EXPECT_GT(x.all.Explained(), y.all.Explained() - 0.02) << mix.name;
    mixed_now.Add(x.all);
    mixed_before.Add(y.all);
  }
  std::printf("mixes: %.3f (before %.3f)\n", mixed_now.Explained(), mixed_before.Explained());
  EXPECT_GT(mixed_now.Explained(), mixed_before.Explained() + 0.02);
}

// Held out: the rig is fitted to one half of the shapes (the actor's range-of-motion take) and
// evaluated on the other half, against the default rig on that half.
TEST(ExpressionEvaluationIct, ActorFitHeldOut) {
  if (!std::filesystem::exists(IctNeutral()) || !std::filesystem::is_directory(IctFolder()))
    GTEST_SKIP() << IctNeutral() << " or " << IctFolder() << " is not present";
  std::vector<ExpressionShape> fit_half, test_half;
  for (size_t i = 0; i < Ict().shapes.size(); ++i) (i % 2 ? test_half : fit_half).push_back(Ict().shapes[i]);
  EvaluationOptions o;
  ExpressionEvaluator plain(Ict().neutral, o);
  std::vector<std::vector<Eigen::Vector3d>> held;
  for (const auto& s : fit_half) {
    held.emplace_back();
    for (int v : plain.marker_vertices()) held.back().push_back(s.positions_mm[v].cast<double>());
  }
  ActorFitSummary summary;
  o.rig = FitRigToActor(plain.face(), plain.marker_vertices(), held, {}, &summary);
  std::printf("fit: %d muscles, IK residual on the fitted half %.2f -> %.2f mm RMS, %d iterations (%s)\n",
              summary.muscles_fitted, summary.initial_rms_mm, summary.final_rms_mm, summary.iterations,
              summary.message.c_str());
  EXPECT_LE(summary.final_rms_mm, summary.initial_rms_mm + 1e-9);
  ExpressionEvaluator fitted(Ict().neutral, o);
  const EvaluationReport before = plain.EvaluateAll(test_half), after = fitted.EvaluateAll(test_half);
  const EvaluationReport before_fit = plain.EvaluateAll(fit_half), after_fit = fitted.EvaluateAll(fit_half);
  std::printf("held-out half: explained %.3f -> %.3f (IK residual %.2f -> %.2f mm); fitted half %.3f -> %.3f\n",
              before.overall.Explained(), after.overall.Explained(), before.mean_ik_rms_mm, after.mean_ik_rms_mm,
              before_fit.overall.Explained(), after_fit.overall.Explained());
  std::printf("%s\n", after.Markdown().c_str());
}

}  // namespace
}  // namespace facecap::perform

namespace facecap::perform {
namespace {

TEST(ExpressionEvaluation, DenseLayoutsGetTheirMarkersOnDistinctVertices) {
  for (const char* name : {"dense_24", "dense_40"}) {
    EvaluationOptions o;
    o.layout = LoadTrackingLayout(std::string(FACECAP_SOURCE_DIR) + "/assets/markers/" + name + ".json");
    ExpressionEvaluator evaluator(DefaultFaceMesh(), o);
    std::vector<int> v = evaluator.marker_vertices();
    EXPECT_EQ(v.size(), static_cast<size_t>(o.layout.size())) << name;
    EXPECT_EQ(evaluator.marker_names().front(), "forehead");  // the default 12 first
    std::sort(v.begin(), v.end());
    EXPECT_EQ(std::unique(v.begin(), v.end()), v.end()) << name;
    // Each canonical position is on the default face's surface (a vertex within 0.05 mm).
    for (const auto& m : o.layout.markers) {
      float best = 1e9f;
      for (const auto& p : DefaultFaceMesh().positions_mm)
        best = std::min(best, (p.cast<double>() - m.position_mm).cast<float>().norm());
      EXPECT_LT(best, 0.05f) << name << " " << m.name;
    }
  }
}

}  // namespace
}  // namespace facecap::perform

namespace facecap::perform {
namespace {

TEST(ExpressionEvaluation, ExpressionGroupsKeepMirrorsTogether) {
  EXPECT_EQ(ExpressionGroup("browInnerUp_L"), "browInnerUp");
  EXPECT_EQ(ExpressionGroup("browInnerUp_R"), "browInnerUp");
  EXPECT_EQ(ExpressionGroup("mouthLeft"), ExpressionGroup("mouthRight"));
  EXPECT_EQ(ExpressionGroup("jawOpen"), "jawOpen");
  EXPECT_EQ(ExpressionGroup("_L"), "_L");  // nothing before the suffix: its own group
}

// A report whose expression i scores `explained[i]` on a displacement of 1 mm^2.
EvaluationReport FakeReport(const std::vector<std::string>& names, const std::vector<double>& explained) {
  EvaluationReport r;
  for (size_t i = 0; i < names.size(); ++i) {
    ExpressionScore e;
    e.name = names[i];
    e.all.vertices = 1;
    e.all.displacement_sq = 1.0;
    e.all.error_sq = 1.0 - explained[i];
    r.overall.Add(e.all);
    r.expressions.push_back(e);
  }
  return r;
}

TEST(ExpressionEvaluation, LeaveOneGroupOutChoosesOnTheOtherGroups) {
  const std::vector<std::string> names = {"a_L", "a_R", "b", "c"};
  // Setting 0 is best on a, setting 1 on b and c: a fold holding out a picks 1 (better on b, c).
  const EvaluationReport s0 = FakeReport(names, {0.9, 0.9, 0.2, 0.2}), s1 = FakeReport(names, {0.1, 0.1, 0.8, 0.8});
  const LeaveOneGroupOutResult r = LeaveOneGroupOut({s0, s1});
  ASSERT_EQ(r.groups, (std::vector<std::string>{"a", "b", "c"}));
  EXPECT_EQ(r.chosen, (std::vector<int>{1, 0, 0}));
  // Held out: a by setting 1 (0.1, 0.1); b, c by setting 0 (0.2 each).
  EXPECT_NEAR(r.held_out.Explained(), 1.0 - (0.9 + 0.9 + 0.8 + 0.8) / 4.0, 1e-12);
  EXPECT_EQ(r.held_out.vertices, 4);
  // One setting: the held-out score is its own overall.
  EXPECT_NEAR(LeaveOneGroupOut({s0}).held_out.Explained(), s0.overall.Explained(), 1e-12);
  EXPECT_THROW(LeaveOneGroupOut({}), Error);
  EXPECT_THROW(LeaveOneGroupOut({s0, FakeReport({"a_L", "a_R", "b", "d"}, {0, 0, 0, 0})}), Error);
  EXPECT_THROW(LeaveOneGroupOut({FakeReport({"a_L", "a_R"}, {0, 0})}), Error);
}

TEST(ExpressionEvaluation, LeaveOneGroupOutOnTheGoals) {
  const std::vector<std::string> names = {"a_L", "a_R", "b", "c"};
  // Baselines 0.5 everywhere: setting 0 misses a (0.4 < 0.5) but is best overall; setting 1 meets every
  // goal. On the overall every fold picks 0; on the goals the folds that see a pick 1, and the fold
  // holding a out (both settings meet the goals on b and c) picks 0 by the overall.
  EvaluationReport s0 = FakeReport(names, {0.4, 0.4, 0.99, 0.99}), s1 = FakeReport(names, {0.55, 0.55, 0.55, 0.55});
  for (EvaluationReport* r : {&s0, &s1})
    for (auto& e : r->expressions) e.all.baseline_error_sq = 0.5;
  EXPECT_TRUE(MissesExpressionGoals(s0.expressions[0]));
  EXPECT_FALSE(MissesExpressionGoals(s1.expressions[0]));
  const LeaveOneGroupOutResult goals = LeaveOneGroupOut({s0, s1}, SelectionCriterion::kGoals);
  EXPECT_EQ(goals.chosen, (std::vector<int>{0, 1, 1}));
  EXPECT_EQ(goals.held_out_misses, 2);
  EXPECT_NEAR(goals.held_out.Explained(), 1.0 - (0.6 + 0.6 + 0.45 + 0.45) / 4.0, 1e-12);
  const LeaveOneGroupOutResult overall = LeaveOneGroupOut({s0, s1});
  EXPECT_EQ(overall.chosen, (std::vector<int>{0, 0, 0}));
  EXPECT_EQ(overall.held_out_misses, 2);
  EXPECT_EQ(LeaveOneGroupOut({s1}, SelectionCriterion::kGoals).held_out_misses, 0);
  // A marker moving >= 2 mm needs 0.5 even when the baseline is lower.
  ExpressionScore moving = s1.expressions[0];
  moving.all.error_sq = 0.7;  // explained 0.3
  moving.all.baseline_error_sq = 0.9;
  moving.max_marker_move_mm = 1.9;
  EXPECT_FALSE(MissesExpressionGoals(moving));
  moving.max_marker_move_mm = 2.0;
  EXPECT_TRUE(MissesExpressionGoals(moving));
}

}  // namespace
}  // namespace facecap::perform

#include <algorithm>
#include <tuple>

#include "facecap/face/muscle_rig.h"

namespace facecap::perform {
namespace {

// Session 6: the medial frontalis sheet, the upper lip's elevator sheets and the zygomatic minor
// (docs/face.md). Measured on ICT (docs/benchmarks.md, "Issue 12 (session 6)"): the rig's reach on
// browInnerUp 0.30 -> 0.66, mouthShrugUpper 0.63 -> 0.91, mouthUpperUp 0.68 -> 0.79, smile 0.77 ->
// 0.83; the IK residual 1.78 -> 1.70 mm; the 12-marker explained unchanged (0.855 -> 0.855; held
// out by leave one group out 0.843 -> 0.843): the markers do not tell the IK to use them.
TEST(ExpressionEvaluationIct, Session6RigReachesTheSmallShapes) {
  if (!std::filesystem::exists(IctNeutral()) || !std::filesystem::is_directory(IctFolder()))
    GTEST_SKIP() << IctNeutral() << " or " << IctFolder() << " is not present";
  // The session-5 rig: the default rig without the six muscles of session 6.
  face::MuscleRig old_rig = face::LoadMuscleRig(DefaultRigPath());
  auto& muscles = old_rig.muscles;
  muscles.erase(std::remove_if(muscles.begin(), muscles.end(),
                               [](const face::Muscle& m) {
                                 return m.name.rfind("frontalis_medial", 0) == 0 ||
                                        m.name.rfind("zygomatic_minor", 0) == 0 ||
                                        m.name.rfind("upper_lip_elevator", 0) == 0;
                               }),
                muscles.end());
  ASSERT_EQ(old_rig.muscles.size(), 37u);
  std::filesystem::create_directories(FACECAP_TEST_TMP);
  const std::string old_path = std::string(FACECAP_TEST_TMP) + "/session5_rig.json";
  face::SaveMuscleRig(old_rig, old_path);
  EvaluationOptions old_options;
  old_options.rig_path = old_path;
  EvaluationOptions now_options;  // session 6's 43 (its medial frontalis as sessions 6-8 had it)
  now_options.rig_path = Session8RigPath();
  ExpressionEvaluator now(Ict().neutral, now_options), before(Ict().neutral, old_options);
  ASSERT_EQ(now.face().DofCount(), 44);
  const EvaluationReport a = now.EvaluateAll(Ict().shapes), b = before.EvaluateAll(Ict().shapes);
  std::printf("overall %.3f (before %.3f), ceiling %.3f (%.3f), IK %.2f mm (%.2f), worse %d (%d)\n",
              a.overall.Explained(), b.overall.Explained(), a.overall.CeilingExplained(), b.overall.CeilingExplained(),
              a.mean_ik_rms_mm, b.mean_ik_rms_mm, a.worse_than_baseline, b.worse_than_baseline);
  EXPECT_GT(a.overall.Explained(), 0.845);
  EXPECT_GT(a.overall.Explained(), b.overall.Explained() - 0.005);
  EXPECT_LE(a.worse_than_baseline, 5);
  EXPECT_LT(a.mean_ik_rms_mm, b.mean_ik_rms_mm - 0.05);
  EXPECT_LT(a.mean_final_rms_mm, 0.05);
  EXPECT_GT(a.overall.CeilingExplained(), b.overall.CeilingExplained());
  for (size_t i = 0; i < a.expressions.size(); ++i) {
    const auto& e = a.expressions[i];
    const double reach = e.all.CeilingExplained(), old_reach = b.expressions[i].all.CeilingExplained();
    std::printf("%-16s explained %.2f (before %.2f, RBF %.2f), reach %.2f (before %.2f)\n", e.name.c_str(),
                e.all.Explained(), b.expressions[i].all.Explained(), e.all.BaselineExplained(), reach, old_reach);
    EXPECT_GE(reach, old_reach - 0.005) << e.name;  // more DOFs never reach less
    const bool brow_inner = e.name.rfind("browInnerUp", 0) == 0, upper_up = e.name.rfind("mouthUpperUp", 0) == 0;
    const bool smile = e.name.rfind("mouthSmile", 0) == 0, shrug = e.name == "mouthShrugUpper";
    const double least_reach = brow_inner ? 0.6 : shrug ? 0.85 : upper_up ? 0.75 : smile ? 0.8 : -1e9;
    EXPECT_GT(reach, least_reach) << e.name;
    if (shrug) {
      EXPECT_GT(e.all.Explained(), 0.9);  // was 0.88
    }
    if (e.max_marker_move_mm >= 2.0) {
      EXPECT_GT(e.all.Explained(), 0.5) << e.name;
    }
  }
  // Held out: leave one group out over the corrective layer's trust settings, for each rig.
  std::vector<EvaluationReport> settings_now = {a}, settings_before = {b};
  for (const auto& [w, full, none] :
       std::vector<std::tuple<double, double, double>>{{0.4, 0.2, 0.4}, {0.2, 0.1, 0.3}}) {
    EvaluationOptions o_now = now_options, o_before = old_options;
    for (EvaluationOptions* o : {&o_now, &o_before}) {
      o->compute_ceiling = false;
      o->pipeline.corrective.min_muscle_weight = w;
      o->pipeline.corrective.trust_full_below = full;
      o->pipeline.corrective.trust_none_above = none;
    }
    settings_now.push_back(ExpressionEvaluator(Ict().neutral, o_now).EvaluateAll(Ict().shapes));
    settings_before.push_back(ExpressionEvaluator(Ict().neutral, o_before).EvaluateAll(Ict().shapes));
  }
  const LeaveOneGroupOutResult held_now = LeaveOneGroupOut(settings_now),
                               held_before = LeaveOneGroupOut(settings_before);
  std::printf("leave one group out: %.3f (before %.3f) over %zu groups\n", held_now.held_out.Explained(),
              held_before.held_out.Explained(), held_now.groups.size());
  EXPECT_EQ(held_now.groups.size(), 13u);
  EXPECT_GT(held_now.held_out.Explained(), 0.83);
  EXPECT_GT(held_now.held_out.Explained(), held_before.held_out.Explained() - 0.01);
}

}  // namespace
}  // namespace facecap::perform

namespace facecap::perform {
namespace {

// Session 7: the motion the muscles are not trusted with is spread half by a thin plate (the
// classic marker-driven deformation) and half by the surface RBF, the thin plate fading over what the
// jaw carries (corrective_layer.h, `plate_share`). Measured on ICT (docs/benchmarks.md, "Issue 12
// (session 7)"): worse than the thin-plate baseline 5 -> 2 of 20 (browInnerUp x2, whose rig ceiling
// lies below the baseline), overall 0.855 -> 0.847; chosen by leave one group out on the goals (in 11
// of 13 folds).
TEST(ExpressionEvaluationIct, Session7ThinPlateShare) {
  if (!std::filesystem::exists(IctNeutral()) || !std::filesystem::is_directory(IctFolder()))
    GTEST_SKIP() << IctNeutral() << " or " << IctFolder() << " is not present";
  const auto options = [](double plate_share, double min_muscle_weight) {
    EvaluationOptions o;
    o.compute_ceiling = false;
    o.pipeline.corrective.plate_share = plate_share;
    o.pipeline.corrective.min_muscle_weight = min_muscle_weight;
    return o;
  };
  EvaluationOptions defaults;
  defaults.compute_ceiling = false;
  ExpressionEvaluator now(Ict().neutral, defaults), before(Ict().neutral, options(0.0, 0.2));
  const EvaluationReport a = now.EvaluateAll(Ict().shapes), b = before.EvaluateAll(Ict().shapes);
  std::printf("overall %.3f (session 6: %.3f), worse than the thin plate %d (%d), IK %.2f mm, after %.3f mm\n",
              a.overall.Explained(), b.overall.Explained(), a.worse_than_baseline, b.worse_than_baseline,
              a.mean_ik_rms_mm, a.mean_final_rms_mm);
  EXPECT_EQ(b.worse_than_baseline, 5);
  EXPECT_LE(a.worse_than_baseline, 2);
  EXPECT_GT(a.overall.Explained(), 0.84);
  EXPECT_LT(a.mean_final_rms_mm, 0.05);  // through the markers
  for (size_t i = 0; i < a.expressions.size(); ++i) {
    const auto& e = a.expressions[i];
    std::printf("%-16s explained %.3f (session 6: %.3f, RBF %.3f)\n", e.name.c_str(), e.all.Explained(),
                b.expressions[i].all.Explained(), e.all.BaselineExplained());
    if (e.name.rfind("browInnerUp", 0) == 0)
      EXPECT_GT(e.all.Explained(), 0.58) << e.name;  // was 0.51-0.52; the rig's ceiling 0.66, RBF 0.69
    else
      EXPECT_GE(e.all.Explained(), e.all.BaselineExplained()) << e.name;
    if (e.max_marker_move_mm >= 2.0) {
      EXPECT_GT(e.all.Explained(), 0.5) << e.name;
    }
  }
  // Mixes of two or three at partial intensities (as in MuscleTrustOnShapesAndMixes).
  const std::vector<IctMixSpec> mixes = SixIctMixes();
  ScoreSums mixed_now, mixed_before;
  int mixes_worse_now = 0, mixes_worse_before = 0;
  for (const auto& [names, weights] : mixes) {
    const ExpressionShape mix = IctMix(names, weights);
    const ExpressionScore x = now.Evaluate(mix), y = before.Evaluate(mix);
    std::printf("%-56s explained %.3f (session 6: %.3f, RBF %.3f)\n", mix.name.c_str(), x.all.Explained(),
                y.all.Explained(), x.all.BaselineExplained());
    EXPECT_LT(x.final_rms_mm, 0.05) << mix.name;
    mixes_worse_now += x.all.Explained() < x.all.BaselineExplained();
    mixes_worse_before += y.all.Explained() < y.all.BaselineExplained();
    mixed_now.Add(x.all);
    mixed_before.Add(y.all);
  }
  std::printf("mixes %.3f (session 6: %.3f), worse than the thin plate %d (%d)\n", mixed_now.Explained(),
              mixed_before.Explained(), mixes_worse_now, mixes_worse_before);
  EXPECT_GT(mixed_now.Explained(), 0.81);  // session 6: 0.835 (the jaw mixes lose 0.04)
  EXPECT_LT(mixes_worse_now, mixes_worse_before);
  // Held out: leave one group out, each fold choosing on the goals on the other 12 groups.
  const std::vector<EvaluationReport> settings = {
      b, a, ExpressionEvaluator(Ict().neutral, options(0.25, 0.2)).EvaluateAll(Ict().shapes),
      ExpressionEvaluator(Ict().neutral, options(0.75, 0.0)).EvaluateAll(Ict().shapes)};
  const LeaveOneGroupOutResult held = LeaveOneGroupOut(settings, SelectionCriterion::kGoals);
  const LeaveOneGroupOutResult held_session6 = LeaveOneGroupOut({b}, SelectionCriterion::kGoals);
  int chose_default = 0;
  for (int c : held.chosen) chose_default += c == 1;
  std::printf(
      "leave one group out (goals): %.3f, %d held-out shapes miss the goals (session 6: %.3f, %d); "
      "the default chosen in %d of %zu folds\n",
      held.held_out.Explained(), held.held_out_misses, held_session6.held_out.Explained(),
      held_session6.held_out_misses, chose_default, held.chosen.size());
  // Held out the count does not improve (6 against session 6's 5): a mirror pair held out is the only
  // evidence for its own margin (browOuterUp's fold picks the 0.75 share, which drops it below 0.5).
  EXPECT_GT(held.held_out.Explained(), 0.84);
  EXPECT_LE(held.held_out_misses, 6);
  EXPECT_GE(chose_default, 10);
}

// Session 8: the lips' seal over an open jaw (assets/rigs/default_seal.json, opt-in). It removes
// mouthClose's IK residual and lifts the rig's reach, but with 12 markers the muscles' mix between the
// markers is worse than what the corrective layer made of the old miss, so the default rig keeps the 43.
TEST(ExpressionEvaluationIct, Session8LipSeal) {
  if (!std::filesystem::exists(IctNeutral()) || !std::filesystem::is_directory(IctFolder()))
    GTEST_SKIP() << IctNeutral() << " or " << IctFolder() << " is not present";
  EvaluationOptions plain, seal;
  seal.rig_path = std::string(FACECAP_SOURCE_DIR) + "/assets/rigs/default_seal.json";
  const EvaluationReport a = ExpressionEvaluator(Ict().neutral, plain).EvaluateAll(Ict().shapes);
  ExpressionEvaluator with_seal(Ict().neutral, seal);
  ASSERT_EQ(with_seal.face().DofCount(), 45);
  const EvaluationReport b = with_seal.EvaluateAll(Ict().shapes);
  std::printf("default: overall %.3f, worse %d, IK %.3f mm, ceiling %.3f; seal: %.3f, %d, %.3f mm, %.3f\n",
              a.overall.Explained(), a.worse_than_baseline, a.mean_ik_rms_mm, a.overall.CeilingExplained(),
              b.overall.Explained(), b.worse_than_baseline, b.mean_ik_rms_mm, b.overall.CeilingExplained());
  // The default rig: session 7's numbers (session 9 changed only its medial frontalis: the brows).
  EXPECT_GT(a.overall.Explained(), 0.845);
  EXPECT_LE(a.worse_than_baseline, 2);
  EXPECT_GT(a.mean_ik_rms_mm, 1.65);
  // The seal: the IK residual falls 1.70 -> 1.39 mm (mouthClose 6.53 -> 0.4), the reach 0.64 -> 0.72.
  EXPECT_LT(b.mean_ik_rms_mm, 1.45);
  EXPECT_LT(b.mean_ik_rms_mm, a.mean_ik_rms_mm - 0.25);
  EXPECT_GT(b.overall.CeilingExplained(), a.overall.CeilingExplained() + 0.05);
  EXPECT_LE(b.worse_than_baseline, 2);
  EXPECT_LT(b.mean_final_rms_mm, 0.05);
  for (size_t i = 0; i < b.expressions.size(); ++i) {
    const ExpressionScore& x = b.expressions[i];
    const ExpressionScore& y = a.expressions[i];
    std::printf("%-16s explained %.3f (default %.3f), IK %.2f mm (%.2f), ceiling %.2f (%.2f)\n", x.name.c_str(),
                x.all.Explained(), y.all.Explained(), x.ik_rms_mm, y.ik_rms_mm, x.all.CeilingExplained(),
                y.all.CeilingExplained());
    if (x.max_marker_move_mm >= 2.0) {
      EXPECT_GT(x.all.Explained(), 0.5) << x.name;
    }
    EXPECT_GE(x.all.CeilingExplained(), y.all.CeilingExplained() - 0.01) << x.name;  // one more DOF
    if (x.name == "mouthClose") {
      EXPECT_GT(y.ik_rms_mm, 5.0);
      EXPECT_LT(x.ik_rms_mm, 1.0);
      EXPECT_GT(x.all.CeilingExplained(), 0.75);               // was 0.42
      EXPECT_LT(x.all.Explained(), y.all.Explained() - 0.05);  // the trade: 0.84 -> 0.75 with 12 markers
    } else {
      EXPECT_NEAR(x.all.Explained(), y.all.Explained(), 0.02) << x.name;  // the seal stays out of the rest
    }
  }
  // The trade, overall: 0.847 -> 0.828 with 12 markers; with 24 (a chin marker) the seal gains.
  EXPECT_LT(b.overall.Explained(), a.overall.Explained());
  EXPECT_GT(b.overall.Explained(), 0.82);
  EvaluationOptions plain24 = plain, seal24 = seal;
  plain24.layout = seal24.layout =
      LoadTrackingLayout(std::string(FACECAP_SOURCE_DIR) + "/assets/markers/dense_24.json");
  plain24.compute_ceiling = seal24.compute_ceiling = false;
  const EvaluationReport a24 = ExpressionEvaluator(Ict().neutral, plain24).EvaluateAll(Ict().shapes);
  const EvaluationReport b24 = ExpressionEvaluator(Ict().neutral, seal24).EvaluateAll(Ict().shapes);
  std::printf("24 markers: default %.4f (IK %.2f mm), seal %.4f (IK %.2f mm)\n", a24.overall.Explained(),
              a24.mean_ik_rms_mm, b24.overall.Explained(), b24.mean_ik_rms_mm);
  EXPECT_GT(b24.overall.Explained(), a24.overall.Explained());
  EXPECT_LT(b24.mean_ik_rms_mm, a24.mean_ik_rms_mm - 0.2);
}

}  // namespace
}  // namespace facecap::perform

namespace facecap::perform {
namespace {

// Session 9: the medial frontalis on a mobile galea (docs/face.md, "Session 9"). Its belly is shorter
// (39 mm, was 56) and its origin line glides toward the brow by 0.4 of the brow's lift, the skin above
// it with it, so the sheet makes ICT's browInnerUp: the inner brow up, the forehead above it down and
// forward. Measured (docs/benchmarks.md, "Issue 12 (session 9)"): browInnerUp 0.612 / 0.613 -> 0.714 /
// 0.724 (thin plate 0.685 / 0.686), the rig's ceiling on it 0.66 -> 0.74, worse than the thin plate 2 ->
// 0 of 20; every other shape within 0.005.
TEST(ExpressionEvaluationIct, Session9FrontalisOnTheGalea) {
  if (!std::filesystem::exists(IctNeutral()) || !std::filesystem::is_directory(IctFolder()))
    GTEST_SKIP() << IctNeutral() << " or " << IctFolder() << " is not present";
  EvaluationOptions old_options;
  old_options.rig_path = Session8RigPath();
  ExpressionEvaluator now(Ict().neutral), before(Ict().neutral, old_options);
  const EvaluationReport a = now.EvaluateAll(Ict().shapes), b = before.EvaluateAll(Ict().shapes);
  std::printf(
      "overall %.4f (session 8: %.4f), worse than the thin plate %d (%d), ceiling %.3f (%.3f), IK %.3f mm "
      "(%.3f)\n",
      a.overall.Explained(), b.overall.Explained(), a.worse_than_baseline, b.worse_than_baseline,
      a.overall.CeilingExplained(), b.overall.CeilingExplained(), a.mean_ik_rms_mm, b.mean_ik_rms_mm);
  EXPECT_EQ(b.worse_than_baseline, 2);  // browInnerUp x2 (the old code)
  EXPECT_EQ(a.worse_than_baseline, 0);
  EXPECT_GT(a.overall.Explained(), 0.845);
  EXPECT_GT(a.overall.Explained(), b.overall.Explained() - 0.001);
  EXPECT_LT(a.mean_final_rms_mm, 0.05);  // through the markers
  EXPECT_LT(a.mean_ik_rms_mm, b.mean_ik_rms_mm);
  for (size_t i = 0; i < a.expressions.size(); ++i) {
    const auto &e = a.expressions[i], &old = b.expressions[i];
    std::printf("%-16s explained %.3f (session 8: %.3f, RBF %.3f), ceiling %.3f (%.3f), IK %.2f mm (%.2f)\n",
                e.name.c_str(), e.all.Explained(), old.all.Explained(), e.all.BaselineExplained(),
                e.all.CeilingExplained(), old.all.CeilingExplained(), e.ik_rms_mm, old.ik_rms_mm);
    EXPECT_FALSE(MissesExpressionGoals(e)) << e.name;
    if (e.name.rfind("browInnerUp", 0) == 0) {
      EXPECT_LT(old.all.Explained(), old.all.BaselineExplained()) << e.name;  // 0.61 vs 0.69
      EXPECT_GT(e.all.Explained(), 0.70) << e.name;
      EXPECT_GT(e.all.Explained(), e.all.BaselineExplained() + 0.02) << e.name;
      EXPECT_LT(old.all.CeilingExplained(), old.all.BaselineExplained()) << e.name;  // 0.66: the rig could not
      EXPECT_GT(e.all.CeilingExplained(), e.all.BaselineExplained() + 0.03) << e.name;
    } else {
      EXPECT_NEAR(e.all.Explained(), old.all.Explained(), 0.006) << e.name;
      EXPECT_GE(e.all.CeilingExplained(), old.all.CeilingExplained() - 0.005) << e.name;
    }
  }
  // The six mixes of sessions 5-8: none below the thin plate, none worse than with the old sheet.
  const std::vector<IctMixSpec> mixes = SixIctMixes();
  ScoreSums mixed_now, mixed_before;
  for (const auto& [names, weights] : mixes) {
    const ExpressionShape mix = IctMix(names, weights);
    const ExpressionScore x = now.Evaluate(mix), y = before.Evaluate(mix);
    std::printf("%-56s explained %.3f (session 8: %.3f, RBF %.3f)\n", mix.name.c_str(), x.all.Explained(),
                y.all.Explained(), x.all.BaselineExplained());
    EXPECT_LT(x.final_rms_mm, 0.05) << mix.name;
    EXPECT_GE(x.all.Explained(), x.all.BaselineExplained()) << mix.name;
    EXPECT_GT(x.all.Explained(), y.all.Explained() - 0.005) << mix.name;
    mixed_now.Add(x.all);
    mixed_before.Add(y.all);
  }
  std::printf("mixes %.4f (session 8: %.4f)\n", mixed_now.Explained(), mixed_before.Explained());
  EXPECT_GT(mixed_now.Explained(), mixed_before.Explained());
  // Held out: leave one group out on the goals over session 7's four settings of the layer, each fold
  // choosing on the other 12 groups; and with both rigs' settings together (the rig chosen per fold too).
  const auto settings = [](const std::string& rig_path) {
    std::vector<EvaluationReport> out;
    for (const auto& [share, weight] :
         std::vector<std::pair<double, double>>{{0.5, 0.2}, {0, 0.2}, {0.25, 0.2}, {0.75, 0}}) {
      EvaluationOptions o;
      o.rig_path = rig_path;
      o.compute_ceiling = false;
      o.pipeline.corrective.plate_share = share;
      o.pipeline.corrective.min_muscle_weight = weight;
      out.push_back(ExpressionEvaluator(Ict().neutral, o).EvaluateAll(Ict().shapes));
    }
    return out;
  };
  const std::vector<EvaluationReport> settings_now = settings(""), settings_before = settings(Session8RigPath());
  std::vector<EvaluationReport> both = settings_now;
  both.insert(both.end(), settings_before.begin(), settings_before.end());
  const LeaveOneGroupOutResult held = LeaveOneGroupOut(settings_now, SelectionCriterion::kGoals),
                               held_before = LeaveOneGroupOut(settings_before, SelectionCriterion::kGoals),
                               held_both = LeaveOneGroupOut(both, SelectionCriterion::kGoals);
  int new_rig_chosen = 0;
  for (int c : held_both.chosen) new_rig_chosen += c < static_cast<int>(settings_now.size());
  std::printf(
      "leave one group out (goals): %.4f, %d held-out misses (session 8: %.4f, %d); both rigs: %.4f, %d, "
      "the new rig chosen in %d of %zu folds\n",
      held.held_out.Explained(), held.held_out_misses, held_before.held_out.Explained(), held_before.held_out_misses,
      held_both.held_out.Explained(), held_both.held_out_misses, new_rig_chosen, held_both.chosen.size());
  for (size_t f = 0; f < held_both.groups.size(); ++f)
    std::printf(" %s:%d", held_both.groups[f].c_str(), held_both.chosen[f]);
  std::printf("\n");
  EXPECT_GT(held.held_out.Explained(), 0.84);
  EXPECT_LE(held.held_out_misses, 2);  // (0 measured; session 8: 6)
  EXPECT_LT(held.held_out_misses, held_before.held_out_misses);
}

}  // namespace
}  // namespace facecap::perform
