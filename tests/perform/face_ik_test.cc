// The IK goals on the default face with the default 12 markers (issue 7): marker residual after IK
// <= 0.5 mm RMS, recovered face vertex RMS vs the true face <= 1 mm, and DLS reaching the JT
// solver's final residual in >= 10x fewer iterations.
#include <gtest/gtest.h>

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
    if (sd.rms_history_mm[i] <= sj.rms_residual_mm) { dls_iters = static_cast<int>(i); break; }
  std::printf("JT: %d iterations to %.4f mm (from %.3f); DLS: %d iterations to the same, %.5f mm final\n",
              sj.iterations, sj.rms_residual_mm, sj.rms_history_mm.front(), dls_iters, sd.rms_residual_mm);
  ASSERT_GT(dls_iters, 0);
  EXPECT_LT(sj.rms_residual_mm, 0.5 * sj.rms_history_mm.front());
  EXPECT_GE(sj.iterations, 10 * dls_iters);
}

}  // namespace
}  // namespace facecap::perform
