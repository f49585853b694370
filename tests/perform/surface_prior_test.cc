#include "facecap/perform/surface_prior.h"

#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>

#include "facecap/core/error.h"
#include "facecap/core/mesh_io.h"
#include "facecap/face/muscle_rig.h"
#include "facecap/perform/face_ik_model.h"
#include "facecap/perform/face_loading.h"
#include "facecap/perform/muscle_ik.h"

namespace facecap::perform {
namespace {

const face::FaceModel& DefaultModel() {
  static const auto model = LoadFaceModel();
  return *model;
}

TEST(SurfacePrior, GramOfTheDefaultRigIsSymmetricPositiveSemiDefinite) {
  const face::FaceModel& m = DefaultModel();
  const Eigen::MatrixXd g = SurfaceSmoothnessGram(m);
  ASSERT_EQ(g.rows(), m.DofCount());
  EXPECT_LT((g - g.transpose()).cwiseAbs().maxCoeff(), 1e-9 * g.cwiseAbs().maxCoeff());
  const Eigen::VectorXd eig = Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(g).eigenvalues();
  EXPECT_GT(eig.minCoeff(), -1e-9 * eig.maxCoeff());
  for (int k = 0; k < m.DofCount(); ++k) EXPECT_GT(g(k, k), 0.0) << m.DofName(k);
  // The FaceIkModel carries it for the IK.
  const FaceIkModel ik(m);
  ASSERT_NE(ik.SmoothnessGram(), nullptr);
  EXPECT_LT((*ik.SmoothnessGram() - g).cwiseAbs().maxCoeff(), 1e-12);
  // No triangles (a mesh of marker points, as the actor fit builds): nothing bends, G = 0.
  Mesh points;
  points.positions_mm = {m.rest().positions_mm[10], m.rest().positions_mm[20]};
  const face::FaceModel bare(points, m.rig());
  EXPECT_EQ(SurfaceSmoothnessGram(bare).cwiseAbs().maxCoeff(), 0.0);
}

// Two muscles that move the same marker vertex alike, one with a narrow field, one twice as broad,
// plus two far away muscles (so 5 DOFs for 1 marker: underdetermined).
struct NarrowAndBroad {
  face::MuscleRig rig;
  int vertex = 0;
};

NarrowAndBroad MakeNarrowAndBroad() {
  const face::FaceModel& m = DefaultModel();
  NarrowAndBroad out;
  out.rig = m.rig();
  const face::Muscle zyg = m.rig().muscles[m.FindDof("zygomatic_major_l")];
  face::Muscle narrow = zyg, broad = zyg;
  narrow.name = "narrow";
  broad.name = "broad";
  broad.falloff_start_mm *= 1.6;
  broad.falloff_end_mm *= 1.6;
  broad.zone_half_angle_rad *= 1.6;
  const face::Muscle far_l = m.rig().muscles[m.FindDof("frontalis_inner_l")];
  face::Muscle far_r = m.rig().muscles[m.FindDof("frontalis_inner_r")];
  out.rig.muscles = {narrow, broad, far_l, far_r};
  // The marker: the vertex nearest the insertion.
  int best = 0;
  for (int v = 0; v < m.rest().VertexCount(); ++v)
    if ((m.rest().positions_mm[v] - zyg.insertion_mm).squaredNorm() <
        (m.rest().positions_mm[best] - zyg.insertion_mm).squaredNorm())
      best = v;
  out.vertex = best;
  return out;
}

TEST(SurfacePrior, TheBroadFieldBendsLessForTheSameMarkerMotion) {
  const NarrowAndBroad nb = MakeNarrowAndBroad();
  const face::FaceModel m(DefaultModel().rest(), nb.rig);
  const Eigen::MatrixXd g = SurfaceSmoothnessGram(m);
  const Eigen::MatrixXd J = m.Jacobian(m.RestDofs(), {nb.vertex});
  const double narrow = g(0, 0) / J.col(0).squaredNorm(), broad = g(1, 1) / J.col(1).squaredNorm();
  std::printf("bending energy per mm^2 at the marker: narrow %.4f, broad %.4f\n", narrow, broad);
  EXPECT_LT(broad, 0.6 * narrow);
}

TEST(SurfacePrior, TheIkPrefersTheSmootherMixWhenUnderdetermined) {
  NarrowAndBroad nb = MakeNarrowAndBroad();
  {  // The narrow muscle made as strong at the marker as the broad one: the effort prior alone splits evenly.
    const face::FaceModel first(DefaultModel().rest(), nb.rig);
    const Eigen::MatrixXd J = first.Jacobian(first.RestDofs(), {nb.vertex});
    nb.rig.muscles[0].strength_mm *= J.col(1).norm() / J.col(0).norm();
  }
  const face::FaceModel m(DefaultModel().rest(), nb.rig);
  const FaceIkModel model(m);
  Eigen::VectorXd truth = model.RestDofs();
  truth(0) = 0.5;  // the narrow muscle made the motion
  std::vector<Eigen::Vector3d> target;
  model.DeformVertices(truth, {nb.vertex}, &target);
  IkProblem p{{nb.vertex}, target, {}};
  IkOptions o;
  o.refine_head_frame = false;
  o.effort_weight_underdetermined = 0.01;
  o.max_iterations = 100;
  Eigen::VectorXd plain = model.RestDofs(), smooth = model.RestDofs();
  o.smoothness_weight_underdetermined = 0.0;
  SolveMuscleIk(model, p, o, &plain);
  o.smoothness_weight_underdetermined = 0.3;  // the default
  const IkSummary s = SolveMuscleIk(model, p, o, &smooth);
  std::printf("effort only: narrow %.3f broad %.3f; with the smoothness prior: narrow %.3f broad %.3f (%.3f mm)\n",
              plain(0), plain(1), smooth(0), smooth(1), s.rms_residual_mm);
  EXPECT_NEAR(plain(0), plain(1), 0.05);  // effort alone: even
  EXPECT_GT(smooth(1), 2.0 * smooth(0));  // smoothness: the broad field carries the motion
  // ... and takes the marker most of its way (the rest is the corrective layer's).
  const double move = (target[0] - m.rest().positions_mm[nb.vertex].cast<double>()).norm();
  EXPECT_LT(s.rms_residual_mm, 0.25 * move) << move;
  // Bad option.
  o.smoothness_weight_underdetermined = -1;
  EXPECT_THROW(SolveMuscleIk(model, p, o, &smooth), Error);
}

}  // namespace
}  // namespace facecap::perform
