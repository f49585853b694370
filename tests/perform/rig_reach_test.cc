#include "facecap/perform/rig_reach.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "default_face_fixture.h"
#include "facecap/core/error.h"

namespace facecap::perform {
namespace {

using testing::Face;

TEST(SolveBoxedQuadratic, UnboundedAndActiveBounds) {
  Eigen::MatrixXd H(2, 2);
  H << 2, 0.5, 0.5, 1;
  const Eigen::VectorXd g = Eigen::Vector2d(1, 2);
  const Eigen::VectorXd wide = Eigen::Vector2d::Constant(100), free = H.ldlt().solve(g);
  EXPECT_LT((SolveBoxedQuadratic(H, g, -wide, wide, Eigen::VectorXd::Zero(2), 500) - free).norm(), 1e-8);
  // x(1) capped at 1: the first coordinate is then the minimiser given x(1) = 1.
  const Eigen::VectorXd x = SolveBoxedQuadratic(H, g, -wide, Eigen::Vector2d(100, 1), Eigen::VectorXd::Zero(2), 500);
  EXPECT_NEAR(x(1), 1.0, 1e-12);
  EXPECT_NEAR(x(0), (1.0 - 0.5 * 1.0) / 2.0, 1e-8);
  // A start outside the box is clamped first.
  const Eigen::VectorXd y =
      SolveBoxedQuadratic(H, g, Eigen::Vector2d(0, 0), Eigen::Vector2d(0, 0), Eigen::Vector2d(5, -5), 10);
  EXPECT_EQ(y, Eigen::Vector2d(0, 0));
}

// The rig's own shapes (known DOFs): the reach over every moved vertex explains them to ~0.
TEST(RigReach, RecoversTheRigsOwnShapes) {
  const face::FaceModel& model = *Face().model;
  for (unsigned seed : {1u, 2u, 3u}) {
    const Eigen::VectorXd truth = testing::TrueDofs(model, seed);
    std::vector<Eigen::Vector3f> shape;
    model.DeformGeometric(std::vector<double>(truth.data(), truth.data() + truth.size()), &shape);
    std::vector<int> moved;
    std::vector<Eigen::Vector3f> targets;
    for (int v = 0; v < model.rest().VertexCount(); ++v)
      if ((shape[v] - model.rest().positions_mm[v]).norm() > 0.5f) moved.push_back(v), targets.push_back(shape[v]);
    ASSERT_GT(moved.size(), 100u);
    const ReachSummary r = FitRigToVertices(model, moved, targets);
    EXPECT_GT(r.steps, 0);
    EXPECT_LT(r.error_sq_mm2, 1e-4 * r.start_error_sq_mm2) << r.message << " seed " << seed;
    for (int k = 0; k < model.DofCount(); ++k) {
      EXPECT_GE(r.dofs(k), model.DofMin(k));
      EXPECT_LE(r.dofs(k), model.DofMax(k));
    }
  }
}

// A shape outside the rig's range (every moved vertex pushed 3x as far): the fit stays within the
// bounds and explains less than all of it, never more than it started with.
TEST(RigReach, StaysWithinRangesOnAShapeBeyondThem) {
  const face::FaceModel& model = *Face().model;
  std::vector<double> dofs = model.RestDofs();
  dofs[model.FindDof("zygomatic_major_l")] = 1.0;
  std::vector<Eigen::Vector3f> shape;
  model.DeformGeometric(dofs, &shape);
  std::vector<int> moved;
  std::vector<Eigen::Vector3f> targets;
  for (int v = 0; v < model.rest().VertexCount(); ++v) {
    const Eigen::Vector3f d = shape[v] - model.rest().positions_mm[v];
    if (d.norm() > 0.5f) moved.push_back(v), targets.push_back(model.rest().positions_mm[v] + 3.0f * d);
  }
  const ReachSummary r = FitRigToVertices(model, moved, targets);
  EXPECT_NEAR(r.dofs(model.FindDof("zygomatic_major_l")), 1.0, 1e-9);  // at its bound
  EXPECT_GT(r.error_sq_mm2, 0.2 * r.start_error_sq_mm2);
  EXPECT_LE(r.error_sq_mm2, r.start_error_sq_mm2);
}

TEST(RigReach, NoVerticesAndBadInput) {
  const face::FaceModel& model = *Face().model;
  const ReachSummary none = FitRigToVertices(model, {}, {});
  EXPECT_EQ(none.error_sq_mm2, 0.0);
  EXPECT_EQ(none.dofs.size(), model.DofCount());
  EXPECT_EQ(none.dofs.norm(), 0.0);
  const Eigen::Vector3f p = model.rest().positions_mm[0];
  EXPECT_THROW(FitRigToVertices(model, {0, 1}, {p}), Error);
  EXPECT_THROW(FitRigToVertices(model, {model.rest().VertexCount()}, {p}), Error);
  EXPECT_THROW(FitRigToVertices(model, {-1}, {p}), Error);
  EXPECT_THROW(FitRigToVertices(model, {0}, {Eigen::Vector3f(NAN, 0, 0)}), Error);
  ReachOptions bad;
  bad.gauss_newton_steps = 0;
  EXPECT_THROW(FitRigToVertices(model, {0}, {p}, bad), Error);
  bad = {};
  bad.regularisation = -1;
  EXPECT_THROW(FitRigToVertices(model, {0}, {p}, bad), Error);
  std::string why;
  EXPECT_FALSE(bad.IsValid(&why));
  EXPECT_NE(why.find("regularisation"), std::string::npos);
}

}  // namespace
}  // namespace facecap::perform
