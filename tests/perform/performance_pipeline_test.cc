#include "facecap/perform/performance_pipeline.h"

#include <gtest/gtest.h>

#include <cmath>

#include <Eigen/Geometry>
#include <random>

#include "facecap/core/error.h"
#include "perform/default_face_fixture.h"

namespace facecap::perform {
namespace {

using testing::Face;
using testing::TrueDofs;

// head_from_mesh: the tracked head frame differs from the mesh frame by a rigid motion.
Eigen::Isometry3d HeadFromMesh() {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::AngleAxisd(0.2, Eigen::Vector3d(0.1, 1, 0.3).normalized()).toRotationMatrix();
  T.translation() = Eigen::Vector3d(4, -60, -70);
  return T;
}

struct MappedSetup {
  Correspondences correspondences;
  std::vector<Eigen::Vector3d> neutral_in_head;
  Rbf3d rbf;
};

MappedSetup MakeSetup(double noise_mm, unsigned seed) {
  const auto& f = Face();
  MappedSetup s;
  std::mt19937 rng(seed);
  std::normal_distribution<double> n(0, noise_mm);
  const auto T = HeadFromMesh();
  for (int v : f.marker_vertices)
    s.neutral_in_head.push_back(T * f.model->rest().positions_mm[v].cast<double>() +
                                Eigen::Vector3d(n(rng), n(rng), n(rng)));
  // Auto-suggest on the real default face, then the RBF.
  const auto suggestion = SuggestCorrespondences(f.marker_names, s.neutral_in_head, f.canonical_mm, f.anchors,
                                                 f.model->rest().positions_mm);
  s.correspondences = suggestion.correspondences;
  s.rbf = FitMarkerToMeshRbf(s.neutral_in_head, s.correspondences, f.model->rest().positions_mm);
  return s;
}

TEST(PerformancePipeline, AutoSuggestOnTheDefaultFacePicksTheMarkerVertices) {
  const auto& f = Face();
  const MappedSetup s = MakeSetup(0.0, 1);
  for (size_t i = 0; i < f.marker_vertices.size(); ++i)
    EXPECT_EQ(*s.correspondences.VertexOf(static_cast<int>(i)), f.marker_vertices[i]) << f.marker_names[i];
}

TEST(PerformancePipeline, TracksAPerformanceWithinTheGoals) {
  const auto& f = Face();
  const MappedSetup s = MakeSetup(0.1, 2);
  PerformancePipeline pipe(*f.model, s.correspondences, s.rbf, s.neutral_in_head);
  const auto T = HeadFromMesh();
  std::mt19937 rng(3);
  std::normal_distribution<double> n(0, 0.1);
  const Eigen::VectorXd a = TrueDofs(*f.model, 4), b = TrueDofs(*f.model, 5);
  double worst_marker = 0, worst_vertex = 0;
  for (int frame = 0; frame < 12; ++frame) {
    const double w = 0.5 - 0.5 * std::cos(frame * 0.5);
    const Eigen::VectorXd truth = (1 - w) * a + w * b;
    std::vector<Eigen::Vector3f> true_mesh;
    f.model->DeformGeometric(ToStdVector(truth), &true_mesh);
    std::vector<std::optional<Eigen::Vector3d>> markers;
    for (int v : f.marker_vertices)
      markers.push_back(T * true_mesh[v].cast<double>() + Eigen::Vector3d(n(rng), n(rng), n(rng)));
    if (frame == 6) markers[9].reset();  // one marker lost for a frame
    const PerformedFrame out = pipe.Process(markers, frame, frame / 30.0);
    EXPECT_EQ(out.markers_used, frame == 6 ? 11 : 12);
    EXPECT_TRUE(std::isnan(out.residual_mm[9]) == (frame == 6));
    double sum = 0;
    for (size_t i = 0; i < true_mesh.size(); ++i) sum += (out.positions_mm[i] - true_mesh[i]).squaredNorm();
    const double vrms = std::sqrt(sum / true_mesh.size());
    worst_marker = std::max(worst_marker, out.ik.rms_residual_mm);
    worst_vertex = std::max(worst_vertex, vrms);
    EXPECT_GE(out.timings.total_ms, out.timings.ik_ms);
  }
  std::printf("worst marker RMS %.3f mm, worst vertex RMS %.3f mm\n", worst_marker, worst_vertex);
  EXPECT_LE(worst_marker, 0.5);
  EXPECT_LE(worst_vertex, 1.0);
}

TEST(PerformancePipeline, PhysicalModeDrivesTheTissueTowardsTheGeometricFace) {
  const auto& f = Face();
  const MappedSetup s = MakeSetup(0.0, 7);
  PipelineOptions physical;
  physical.physical = true;
  PerformancePipeline pipe(*f.model, s.correspondences, s.rbf, s.neutral_in_head, physical);
  const auto T = HeadFromMesh();
  const Eigen::VectorXd truth = TrueDofs(*f.model, 8);
  std::vector<Eigen::Vector3f> geometric;
  f.model->DeformGeometric(ToStdVector(truth), &geometric);
  std::vector<std::optional<Eigen::Vector3d>> markers;
  for (int v : f.marker_vertices) markers.push_back(T * geometric[v].cast<double>());
  double first = 0, last = 0;
  for (int frame = 0; frame < 40; ++frame) {  // hold the expression: the skin settles
    const PerformedFrame out = pipe.Process(markers, frame, frame / 30.0);
    double sum = 0, max_move = 0;
    for (size_t i = 0; i < geometric.size(); ++i) {
      ASSERT_TRUE(out.positions_mm[i].allFinite());
      sum += (out.positions_mm[i] - geometric[i]).squaredNorm();
      max_move =
          std::max(max_move, static_cast<double>((out.positions_mm[i] - f.model->rest().positions_mm[i]).norm()));
    }
    const double rms = std::sqrt(sum / geometric.size());
    if (frame == 0) first = rms;
    last = rms;
    if (frame == 39) {
      EXPECT_GT(max_move, 1.0);  // the skin moved
    }
  }
  std::printf("physical vs geometric vertex RMS: %.3f mm after 1 frame, %.3f mm after 40\n", first, last);
  EXPECT_LT(last, first);
  EXPECT_LT(last, 3.0);  // the tissue equilibrium roughly matches the geometric mode (face docs)
}

TEST(PerformancePipeline, EstimatesTheExpressionPerformed) {
  const auto& f = Face();
  const MappedSetup s = MakeSetup(0.0, 9);
  PipelineOptions opt;
  opt.expressions = face::LoadExpressions(std::string(FACECAP_SOURCE_DIR) + "/assets/expressions/universal.json");
  PerformancePipeline pipe(*f.model, s.correspondences, s.rbf, s.neutral_in_head, opt);
  const auto T = HeadFromMesh();
  int right = 0;
  for (const auto& e : opt.expressions) {
    const std::vector<double> truth = face::ExpressionDofs(f.model->rig(), e, 0.7);
    std::vector<Eigen::Vector3f> p;
    f.model->DeformGeometric(truth, &p);
    std::vector<std::optional<Eigen::Vector3d>> markers;
    for (int v : f.marker_vertices) markers.push_back(T * p[v].cast<double>());
    pipe.Reset();
    const PerformedFrame out = pipe.Process(markers);
    ASSERT_TRUE(out.expression.has_value());
    std::printf("%-9s -> %-9s (confidence %.2f, intensity %.2f)\n", e.name.c_str(), out.expression->name.c_str(),
                out.expression->confidence, out.expression->intensity);
    right += out.expression->name == e.name;
  }
  EXPECT_EQ(right, 6);
  // Without the option there is no estimate.
  PerformancePipeline plain(*f.model, s.correspondences, s.rbf, s.neutral_in_head);
  std::vector<std::optional<Eigen::Vector3d>> none(f.marker_vertices.size());
  EXPECT_FALSE(plain.Process(none).expression.has_value());
  // The capture timestamp rides along for the latency; unknown by default.
  EXPECT_TRUE(std::isnan(plain.Process(none).capture_time_s));
  const PerformedFrame stamped = plain.Process(none, 12, 0.4, 1234.5);
  EXPECT_EQ(stamped.index, 12);
  EXPECT_DOUBLE_EQ(stamped.time_s, 0.4);
  EXPECT_DOUBLE_EQ(stamped.capture_time_s, 1234.5);
}

TEST(PerformancePipeline, MarkersInHeadKeepsTrackedAndOptionallyCarried) {
  TrackedFrame f;
  f.markers.resize(3);
  f.markers[0].status = MarkerStatus::kTracked;
  f.markers[0].point_in_head_mm = Eigen::Vector3d(1, 2, 3);
  f.markers[1].status = MarkerStatus::kCarried;
  f.markers[1].point_in_head_mm = Eigen::Vector3d(4, 5, 6);
  f.markers[2].status = MarkerStatus::kLost;
  f.markers[2].point_in_head_mm = Eigen::Vector3d(7, 8, 9);
  const auto a = MarkersInHead(f);
  ASSERT_EQ(a.size(), 3u);
  EXPECT_EQ(*a[0], Eigen::Vector3d(1, 2, 3));
  EXPECT_FALSE(a[1].has_value());
  EXPECT_FALSE(a[2].has_value());
  const auto b = MarkersInHead(f, true);
  EXPECT_EQ(*b[1], Eigen::Vector3d(4, 5, 6));
  EXPECT_FALSE(b[2].has_value());
  EXPECT_TRUE(MarkersInHead(TrackedFrame{}).empty());
}

// The muscles' trust (issue 12, session 5): a frame the muscles explain keeps their whole
// displacement (the synthetic subject's expressions); markers moved in a way no muscle mix makes
// (the lower lip pushed 8 mm into the face with nothing else moving) lower it, and the face still
// passes through its markers.
TEST(PerformancePipeline, KeepsTheMusclesWhereTheyExplainTheMarkers) {
  const auto& f = Face();
  const MappedSetup s = MakeSetup(0.0, 7);
  PerformancePipeline pipe(*f.model, s.correspondences, s.rbf, s.neutral_in_head);
  const auto T = HeadFromMesh();
  for (unsigned seed : {4u, 5u, 8u}) {
    std::vector<Eigen::Vector3f> true_mesh;
    f.model->DeformGeometric(ToStdVector(TrueDofs(*f.model, seed)), &true_mesh);
    std::vector<std::optional<Eigen::Vector3d>> markers;
    for (int v : f.marker_vertices) markers.push_back(T * true_mesh[v].cast<double>());
    pipe.Reset();
    const PerformedFrame out = pipe.Process(markers);
    EXPECT_EQ(out.muscle_weight, 1.0) << seed;
  }
  std::vector<std::optional<Eigen::Vector3d>> odd;
  const auto& rest = f.model->rest().positions_mm;
  for (size_t i = 0; i < f.marker_vertices.size(); ++i) {
    Eigen::Vector3d p = rest[f.marker_vertices[i]].cast<double>();
    if (f.marker_names[i] == "lower_lip") p += Eigen::Vector3d(6, 0, -8);
    odd.push_back(T * p);
  }
  pipe.Reset();
  const PerformedFrame out = pipe.Process(odd);
  EXPECT_LT(out.muscle_weight, 1.0);
  EXPECT_GE(out.muscle_weight, 0.2);
  for (size_t i = 0; i < f.marker_vertices.size(); ++i) EXPECT_LT(out.final_residual_mm[i], 0.05) << f.marker_names[i];
  EXPECT_FALSE(out.corrective_motion_mm.empty());  // its untrusted share was spread by the layer
  // The output mesh made again from the DOFs and the frame's record (as an export makes it) is the
  // pipeline's, the muscles' scaled share included; a mesh of another size is refused.
  std::vector<Eigen::Vector3f> again;
  f.model->DeformGeometric(ToStdVector(out.dofs), &again);
  ComposeOutputMesh(rest, out.muscle_weight, pipe.corrective_layer(), out.corrective_motion_mm,
                    out.corrective_residual_mm, out.corrective_used, &again);
  ASSERT_EQ(again.size(), out.positions_mm.size());
  double worst_mm = 0;
  for (size_t v = 0; v < again.size(); ++v)
    worst_mm = std::max(worst_mm, double((again[v] - out.positions_mm[v]).norm()));
  EXPECT_LT(worst_mm, 1e-4);
  again.pop_back();
  EXPECT_THROW(ComposeOutputMesh(rest, out.muscle_weight, pipe.corrective_layer(), out.corrective_motion_mm,
                                 out.corrective_residual_mm, out.corrective_used, &again),
               Error);
  PipelineOptions off;
  off.corrective.min_muscle_weight = 1.0;
  PerformancePipeline always(*f.model, s.correspondences, s.rbf, s.neutral_in_head, off);
  EXPECT_EQ(always.Process(odd).muscle_weight, 1.0);
}

TEST(PerformancePipeline, RejectsBadInput) {
  const auto& f = Face();
  const MappedSetup s = MakeSetup(0.0, 6);
  auto short_neutral = s.neutral_in_head;
  short_neutral.pop_back();
  EXPECT_THROW(PerformancePipeline(*f.model, s.correspondences, s.rbf, short_neutral), Error);
  EXPECT_THROW(PerformancePipeline(*f.model, Correspondences(f.marker_names), s.rbf, s.neutral_in_head), Error);
  PerformancePipeline pipe(*f.model, s.correspondences, s.rbf, s.neutral_in_head);
  EXPECT_THROW(pipe.Process({}), Error);
  // Too few markers for the RBF.
  Correspondences few(f.marker_names);
  few.Set(0, f.marker_vertices[0]);
  few.Set(1, f.marker_vertices[1]);
  few.Set(2, f.marker_vertices[2]);
  try {
    FitMarkerToMeshRbf(s.neutral_in_head, few, f.model->rest().positions_mm);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("at least 4"), std::string::npos) << e.what();
  }
  // All markers lost: the rest face, not an error.
  std::vector<std::optional<Eigen::Vector3d>> none(f.marker_vertices.size());
  const PerformedFrame out = pipe.Process(none);
  EXPECT_EQ(out.markers_used, 0);
  EXPECT_LT(out.dofs.norm(), 1e-12);
}

}  // namespace
}  // namespace facecap::perform
