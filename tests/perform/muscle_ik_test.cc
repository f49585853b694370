#include "facecap/perform/muscle_ik.h"

#include <gtest/gtest.h>

#include <random>

#include "facecap/core/error.h"
#include "perform/toy_face_model.h"

namespace facecap::perform {
namespace {

using testing::ToyFaceModel;

// Twelve marker vertices spread over the toy face, at least one under every muscle and the jaw.
std::vector<int> Markers(const ToyFaceModel& m) {
  const std::vector<std::pair<double, double>> xy = {{22, -22}, {-22, -22}, {18, 42}, {-18, 42}, {20, -35}, {-20, -35},
                                                     {0, -50},  {0, 60},    {35, 10}, {-35, 10}, {10, -26}, {-10, -26}};
  std::vector<int> v;
  for (auto [x, y] : xy) v.push_back(m.VertexNear(x, y));
  return v;
}

Eigen::VectorXd TruthDofs(unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0.05, 0.8);
  Eigen::VectorXd x(8);
  for (int k = 0; k < 7; ++k) x(k) = u(rng);
  x(7) = 0.2;
  return x;
}

IkProblem MakeProblem(const ToyFaceModel& m, const Eigen::VectorXd& truth) {
  IkProblem p;
  p.vertices = Markers(m);
  m.DeformVertices(truth, p.vertices, &p.targets_mm);
  return p;
}

TEST(MuscleIk, DlsRecoversKnownContractions) {
  const ToyFaceModel model;
  const Eigen::VectorXd truth = TruthDofs(1);
  const IkProblem p = MakeProblem(model, truth);
  Eigen::VectorXd x = model.RestDofs();
  const IkSummary s = SolveMuscleIk(model, p, {}, &x);
  EXPECT_TRUE(s.converged) << s.message;
  EXPECT_LT(s.rms_residual_mm, 1e-3);
  EXPECT_LT((x - truth).cwiseAbs().maxCoeff(), 1e-3);
  EXPECT_LE(s.iterations, 15);
  ASSERT_EQ(s.residual_mm.size(), 12u);
  EXPECT_EQ(s.rms_history_mm.size(), static_cast<size_t>(s.iterations) + 1);
}

TEST(MuscleIk, FiniteDifferenceJacobianGivesTheSameAnswer) {
  const ToyFaceModel analytic(true), numeric(false);
  const Eigen::VectorXd truth = TruthDofs(2);
  const IkProblem p = MakeProblem(analytic, truth);
  Eigen::VectorXd xa = analytic.RestDofs(), xn = numeric.RestDofs();
  const IkSummary sa = SolveMuscleIk(analytic, p, {}, &xa);
  const IkSummary sn = SolveMuscleIk(numeric, p, {}, &xn);
  EXPECT_LT((xa - xn).norm(), 1e-4);
  EXPECT_GT(sn.model_evaluations, sa.model_evaluations);  // 2 per DOF per iteration
}

TEST(MuscleIk, JacobianTransposeBaselineConvergesButSlowly) {
  const ToyFaceModel model;
  const Eigen::VectorXd truth = TruthDofs(3);
  const IkProblem p = MakeProblem(model, truth);
  IkOptions jt;
  jt.solver = IkSolverKind::kJacobianTranspose;
  jt.jt_max_iterations = 400;
  Eigen::VectorXd xj = model.RestDofs();
  const IkSummary sj = SolveMuscleIk(model, p, jt, &xj);
  EXPECT_LT(sj.rms_residual_mm, 0.5 * sj.rms_history_mm.front());  // it does descend
  // DLS reaches the JT's final residual in far fewer iterations.
  Eigen::VectorXd xd = model.RestDofs();
  const IkSummary sd = SolveMuscleIk(model, p, {}, &xd);
  int dls_iters = -1;
  for (size_t i = 0; i < sd.rms_history_mm.size(); ++i)
    if (sd.rms_history_mm[i] <= sj.rms_residual_mm) {
      dls_iters = static_cast<int>(i);
      break;
    }
  ASSERT_GT(dls_iters, 0);
  std::printf("JT: %d iterations to %.4f mm; DLS: %d iterations to the same\n", sj.iterations, sj.rms_residual_mm,
              dls_iters);
  EXPECT_GE(sj.iterations, 10 * dls_iters);
}

TEST(MuscleIk, BoundsHoldAndUnreachableTargetsLeaveAResidual) {
  const ToyFaceModel model;
  Eigen::VectorXd truth = TruthDofs(4);
  truth(0) = 1.6;  // beyond the contraction range [0, 1]
  const IkProblem p = MakeProblem(model, truth);
  for (IkSolverKind kind : {IkSolverKind::kDampedLeastSquares, IkSolverKind::kJacobianTranspose}) {
    IkOptions o;
    o.solver = kind;
    o.jt_max_iterations = 300;
    Eigen::VectorXd x = model.RestDofs();
    const IkSummary s = SolveMuscleIk(model, p, o, &x);
    EXPECT_LE(x.maxCoeff(), 1.0 + 1e-12);
    EXPECT_GE(x(7), -0.05 - 1e-12);
    EXPECT_GE(s.active_bounds, 1) << IkSolverName(kind);
    EXPECT_GT(s.rms_residual_mm, 0.05) << IkSolverName(kind);
    if (kind == IkSolverKind::kDampedLeastSquares) {
      EXPECT_NEAR(x(0), 1.0, 1e-9);
    }
  }
}

TEST(MuscleIk, MissingMarkersAreIgnoredAndWarmStartTracksAPerformance) {
  const ToyFaceModel model;
  MuscleIk ik(model, {});
  const std::vector<int> markers = Markers(model);
  double worst = 0;
  int total_iters = 0;
  for (int f = 0; f < 20; ++f) {
    Eigen::VectorXd truth = TruthDofs(5);
    truth *= 0.5 + 0.5 * std::sin(0.3 * f);
    IkProblem p = MakeProblem(model, truth);
    p.weights.assign(markers.size(), 1.0);
    if (f % 5 == 3) {  // a marker lost: NaN target, weight 0
      p.weights[8] = 0.0;
      p.targets_mm[8] = Eigen::Vector3d::Constant(std::nan(""));
    }
    const IkSummary s = ik.Solve(p);
    if (f % 5 == 3) {
      EXPECT_TRUE(std::isnan(s.residual_mm[8]));
    }
    worst = std::max(worst, s.rms_residual_mm);
    if (f > 0) total_iters += s.iterations;
  }
  EXPECT_LT(worst, 0.05);  // the temporal term biases slightly towards the previous frame
  EXPECT_LT(total_iters, 19 * 8);
  ik.Reset();
  EXPECT_EQ(ik.dofs(), model.RestDofs());
}

TEST(MuscleIk, RejectsBadInput) {
  const ToyFaceModel model;
  IkProblem p = MakeProblem(model, TruthDofs(6));
  Eigen::VectorXd x = model.RestDofs();
  auto bad = p;
  bad.targets_mm.pop_back();
  EXPECT_THROW(SolveMuscleIk(model, bad, {}, &x), Error);
  bad = p;
  bad.targets_mm[2].x() = std::nan("");
  EXPECT_THROW(SolveMuscleIk(model, bad, {}, &x), Error);
  bad = p;
  bad.weights = {1.0};
  EXPECT_THROW(SolveMuscleIk(model, bad, {}, &x), Error);
  Eigen::VectorXd wrong(3);
  EXPECT_THROW(SolveMuscleIk(model, p, {}, &wrong), Error);
  IkOptions o;
  o.jt_beta = -1;
  EXPECT_THROW(SolveMuscleIk(model, p, o, &x), Error);
  // No markers: nothing to do, not an error.
  IkProblem empty;
  EXPECT_TRUE(SolveMuscleIk(model, empty, {}, &x).converged);
}

TEST(MuscleIk, OptionsJsonRoundTripAndFieldErrors) {
  IkOptions o;
  o.solver = IkSolverKind::kJacobianTranspose;
  o.temporal_weight = 0.2;
  const IkOptions back = IkOptions::FromJson(nlohmann::json::parse(o.ToJson().dump()), "ik");
  EXPECT_EQ(back.solver, IkSolverKind::kJacobianTranspose);
  EXPECT_DOUBLE_EQ(back.temporal_weight, 0.2);
  auto j = o.ToJson();
  j["solver"] = "newton";
  try {
    IkOptions::FromJson(j, "setup.ik");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("setup.ik.solver"), std::string::npos);
  }
  j = o.ToJson();
  j["max_iterations"] = "many";
  EXPECT_THROW(IkOptions::FromJson(j, "setup.ik"), Error);
  j = o.ToJson();
  j["jt_beta"] = 5.0;
  EXPECT_THROW(IkOptions::FromJson(j, "setup.ik"), Error);
}

}  // namespace
}  // namespace facecap::perform
