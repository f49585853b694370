// The IK goals on the default face with the default 12 markers (issue 7): marker residual after IK
// <= 0.5 mm RMS, recovered face vertex RMS vs the true face <= 1 mm, and DLS reaching the JT
// solver's final residual in >= 10x fewer iterations.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <fstream>
#include <random>

#include "facecap/core/error.h"
#include "facecap/core/mesh_io.h"
#include "facecap/face/default_rig.h"
#include "facecap/face/face_model.h"
#include "facecap/perform/face_ik_model.h"
#include "facecap/perform/muscle_ik.h"
#include "perform/default_face_fixture.h"

namespace facecap::perform {
namespace {

using testing::Face;
using testing::TrueDofs;
using testing::VertexRms;

TEST(FaceIk, AdapterJacobianMatchesFiniteDifferences) {
  const auto& f = Face();
  const FaceIkModel model(*f.model);
  // Strictly inside the bounds, so central differences see no clamp.
  const Eigen::VectorXd margin = Eigen::VectorXd::Constant(model.DofCount(), 0.02);
  const Eigen::VectorXd x =
      TrueDofs(*f.model, 7).cwiseMax(model.LowerBounds() + margin).cwiseMin(model.UpperBounds() - margin);
  Eigen::MatrixXd J;
  ASSERT_TRUE(model.VertexJacobian(x, f.marker_vertices, &J));
  std::vector<Eigen::Vector3d> a, b;
  for (int d = 0; d < model.DofCount(); ++d) {
    Eigen::VectorXd xa = x, xb = x;
    xa(d) += 1e-2;
    xb(d) -= 1e-2;
    if (xb(d) < model.Dof(d).lower || xa(d) > model.Dof(d).upper) continue;  // stay inside the clamp
    model.DeformVertices(xa, f.marker_vertices, &a);
    model.DeformVertices(xb, f.marker_vertices, &b);
    // Central differences err by h^2/6 |d3p/dx3|: ~2e-3 mm/rad for the jaw's ~110 mm lever (and
    // its forward slide), far less for the muscles; the bound grows with the column's size.
    for (size_t j = 0; j < a.size(); ++j) {
      const Eigen::Vector3d analytic = J.block<3, 1>(3 * j, d);
      EXPECT_LT(((a[j] - b[j]) / 2e-2 - analytic).norm(), 2e-3 + 2e-5 * analytic.norm())
          << "dof " << d << " marker " << j;
    }
  }
  EXPECT_EQ(model.Dof(f.model->JawDof()).kind, DofKind::kJaw);
}

// Algorithm 2's jaw entry (eq. 3, with the hinge's slide) is the true derivative wherever the jaw
// carries the skin rigidly (jaw weight 1), at any opening.
TEST(FaceIk, PaperJawEntryIsTheJawDerivativeOnTheRigidJaw) {
  const auto& f = Face();
  const FaceIkModel model(*f.model);
  const int jaw = f.model->JawDof();
  std::vector<int> rigid;
  for (int v = 0; v < f.model->rest().VertexCount() && rigid.size() < 20; v += 7)
    if (f.model->JawWeights()[v] == 1.f) rigid.push_back(v);
  ASSERT_GE(rigid.size(), 5u);
  for (double angle : {0.0, 0.1, 0.25}) {
    Eigen::VectorXd x = model.RestDofs();
    x(jaw) = angle;
    Eigen::MatrixXd J;
    ASSERT_TRUE(model.VertexJacobian(x, rigid, &J));
    std::vector<Eigen::Vector3d> e;
    model.DeformVertices(x, rigid, &e);
    const PaperJoint joint = model.Joint(jaw, x);
    for (size_t i = 0; i < rigid.size(); ++i)
      EXPECT_LT((joint.Entry(e[i]) - J.block<3, 1>(3 * i, jaw)).norm(), 1e-3)
          << "vertex " << rigid[i] << " at " << angle;
  }
  // A muscle's entry is eq. 2: from the point to the muscle's origin.
  const PaperJoint m = model.Joint(0, model.RestDofs());
  EXPECT_EQ(m.kind, DofKind::kMuscle);
  EXPECT_LT((m.Entry(Eigen::Vector3d(1, 2, 3)) - (m.origin_mm - Eigen::Vector3d(1, 2, 3))).norm(), 1e-12);
}

TEST(FaceIk, GoalsOnTheDefaultFaceWithTwelveMarkers) {
  const auto& f = Face();
  const FaceIkModel model(*f.model);
  double worst_marker = 0, worst_vertex = 0;
  for (unsigned seed = 1; seed <= 5; ++seed) {
    const Eigen::VectorXd truth = TrueDofs(*f.model, seed);
    IkProblem p;
    p.vertices = f.marker_vertices;
    model.DeformVertices(truth, p.vertices, &p.targets_mm);
    Eigen::VectorXd x = model.RestDofs();
    const IkSummary s = SolveMuscleIk(model, p, {}, &x);
    const double vrms = VertexRms(*f.model, x, truth);
    std::printf("seed %u: marker RMS %.4f mm in %d iterations, vertex RMS %.3f mm\n", seed, s.rms_residual_mm,
                s.iterations, vrms);
    worst_marker = std::max(worst_marker, s.rms_residual_mm);
    worst_vertex = std::max(worst_vertex, vrms);
  }
  EXPECT_LE(worst_marker, 0.5);
  EXPECT_LE(worst_vertex, 1.0);
}

TEST(FaceIk, DlsReachesTheJtResidualInTenTimesFewerIterations) {
  const auto& f = Face();
  const FaceIkModel model(*f.model);
  const Eigen::VectorXd truth = TrueDofs(*f.model, 11);
  IkProblem p;
  p.vertices = f.marker_vertices;
  model.DeformVertices(truth, p.vertices, &p.targets_mm);
  IkOptions jt;
  jt.solver = IkSolverKind::kJacobianTranspose;
  jt.jt_max_iterations = 500;
  Eigen::VectorXd xj = model.RestDofs(), xd = model.RestDofs();
  const IkSummary sj = SolveMuscleIk(model, p, jt, &xj);
  const IkSummary sd = SolveMuscleIk(model, p, {}, &xd);
  int dls_iters = -1;
  for (size_t i = 0; i < sd.rms_history_mm.size(); ++i)
    if (sd.rms_history_mm[i] <= sj.rms_residual_mm) {
      dls_iters = static_cast<int>(i);
      break;
    }
  std::printf("JT: %d iterations to %.4f mm (from %.3f); DLS: %d iterations to the same, %.5f mm final\n",
              sj.iterations, sj.rms_residual_mm, sj.rms_history_mm.front(), dls_iters, sd.rms_residual_mm);
  ASSERT_GT(dls_iters, 0);
  EXPECT_LT(sj.rms_residual_mm, 0.5 * sj.rms_history_mm.front());
  EXPECT_GE(sj.iterations, 10 * dls_iters);
}

// The targets turned and shifted about their centroid, as a head frame that is off would.
std::vector<Eigen::Vector3d> Misframed(const std::vector<Eigen::Vector3d>& g, const Eigen::Vector3d& rotation_rad,
                                       const Eigen::Vector3d& shift_mm) {
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  for (const auto& p : g) c += p;
  c /= static_cast<double>(g.size());
  const Eigen::Matrix3d R = Eigen::AngleAxisd(rotation_rad.norm(), rotation_rad.normalized()).toRotationMatrix();
  std::vector<Eigen::Vector3d> out;
  for (const auto& p : g) out.push_back(c + R * (p - c) + shift_mm);
  return out;
}

TEST(FaceIk, RefinesAHeadFrameThatIsOff) {
  const auto& f = Face();
  const FaceIkModel model(*f.model);
  const Eigen::Vector3d rotation(0.04, -0.02, 0.01);  // 2.6 deg
  const Eigen::Vector3d shift(1.0, -1.5, 0.5);        // 1.9 mm
  IkOptions off;
  off.refine_head_frame = false;
  IkOptions exact;  // no prior: the frame is free within its bounds
  exact.head_rotation_prior = exact.head_shift_prior = 0;
  exact.max_iterations = 100;
  for (unsigned seed = 1; seed <= 3; ++seed) {
    const Eigen::VectorXd truth = TrueDofs(*f.model, seed);
    IkProblem p;
    p.vertices = f.marker_vertices;
    std::vector<Eigen::Vector3d> on_face;
    model.DeformVertices(truth, p.vertices, &on_face);
    p.targets_mm = Misframed(on_face, rotation, shift);
    Eigen::VectorXd x_off = model.RestDofs(), x_on = model.RestDofs(), x_prior = model.RestDofs();
    const IkSummary s_off = SolveMuscleIk(model, p, off, &x_off);
    const IkSummary s_on = SolveMuscleIk(model, p, exact, &x_on);
    const IkSummary s_prior = SolveMuscleIk(model, p, {}, &x_prior);  // the defaults: gated, with priors
    std::printf(
        "seed %u: fixed frame %.3f mm (vertex %.3f); refined %.4f mm (vertex %.3f, %.2f deg); "
        "default priors %.3f mm (vertex %.3f, %.2f deg)\n",
        seed, s_off.rms_residual_mm, VertexRms(*f.model, x_off, truth), s_on.rms_residual_mm,
        VertexRms(*f.model, x_on, truth), s_on.HeadRotationDeg(), s_prior.rms_residual_mm,
        VertexRms(*f.model, x_prior, truth), s_prior.HeadRotationDeg());
    EXPECT_GT(s_off.rms_residual_mm, 0.5);
    EXPECT_EQ(s_off.HeadRotationDeg(), 0.0);
    // Without a prior the correction is the inverse of the misframing, and the face is recovered.
    EXPECT_LT(s_on.rms_residual_mm, 0.02);
    EXPECT_LT(VertexRms(*f.model, x_on, truth), 0.1);
    EXPECT_NEAR(s_on.HeadRotationDeg(), rotation.norm() * 180 / M_PI, 0.1);
    // The corrected targets lie back on the true face.
    for (size_t j = 0; j < on_face.size(); ++j) EXPECT_LT((s_on.targets_mm[j] - on_face[j]).norm(), 0.05);
    // With the default priors: most of the way.
    EXPECT_LT(s_prior.rms_residual_mm, 0.5 * s_off.rms_residual_mm);
    EXPECT_LT(VertexRms(*f.model, x_prior, truth), VertexRms(*f.model, x_off, truth));
  }
}

TEST(FaceIk, ExactTargetsLeaveTheHeadFrameAlone) {
  const auto& f = Face();
  const FaceIkModel model(*f.model);
  IkOptions always;
  always.refine_head_frame_above_mm = 0;  // refine every frame
  const Eigen::VectorXd truth = TrueDofs(*f.model, 4);
  IkProblem p;
  p.vertices = f.marker_vertices;
  model.DeformVertices(truth, p.vertices, &p.targets_mm);
  Eigen::VectorXd x = model.RestDofs();
  const IkSummary s = SolveMuscleIk(model, p, always, &x);
  EXPECT_LT(s.rms_residual_mm, 1e-3);
  EXPECT_LT(s.HeadRotationDeg(), 0.01);
  EXPECT_LT(s.head_shift_mm.norm(), 0.01);
  // Three markers cannot hold a rigid correction and the contractions both: it stays off.
  IkProblem three = p;
  three.vertices.resize(3);
  three.targets_mm = Misframed(std::vector<Eigen::Vector3d>(p.targets_mm.begin(), p.targets_mm.begin() + 3),
                               Eigen::Vector3d(0.05, 0, 0), Eigen::Vector3d::Zero());
  x = model.RestDofs();
  EXPECT_EQ(SolveMuscleIk(model, three, always, &x).HeadRotationDeg(), 0.0);
}

TEST(FaceIk, HeadFrameOptionsAreChecked) {
  IkOptions o;
  std::string why;
  o.head_rotation_prior = -1;
  EXPECT_FALSE(o.IsValid(&why));
  o = {};
  o.max_head_rotation_rad = 2;
  EXPECT_FALSE(o.IsValid(&why));
  o = {};
  o.refine_head_frame_above_mm = -0.1;
  EXPECT_FALSE(o.IsValid(&why));
  o = {};
  o.refine_head_frame = false;
  o.head_shift_prior = 3;
  const IkOptions back = IkOptions::FromJson(o.ToJson(), "ik");
  EXPECT_FALSE(back.refine_head_frame);
  EXPECT_EQ(back.head_shift_prior, 3);
  EXPECT_THROW(IkOptions::FromJson({{"head_rotation_prior", "strong"}}, "ik"), Error);
  // A setup file written before these fields existed keeps the defaults.
  EXPECT_TRUE(IkOptions::FromJson(nlohmann::json::object(), "ik").refine_head_frame);
}

}  // namespace
}  // namespace facecap::perform
