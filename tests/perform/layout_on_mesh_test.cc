#include "facecap/perform/layout_on_mesh.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include "facecap/core/error.h"
#include "facecap/core/mesh_io.h"
#include "facecap/perform/face_loading.h"

namespace facecap::perform {
namespace {

struct Scene {
  Mesh face;
  MarkerLayout layout;
  std::vector<int> vertex;  // nearest default-face vertex per layout marker
};

const Scene& Get() {
  static Scene s = [] {
    Scene s;
    s.face = LoadMesh(DefaultFaceMeshPath(), {MeshUnits::kMillimetres});
    s.layout = LoadDefaultTrackingLayout();
    for (const auto& m : s.layout.markers) {
      int best = 0;
      for (int v = 0; v < s.face.VertexCount(); ++v)
        if ((s.face.positions_mm[v].cast<double>() - m.position_mm).norm() <
            (s.face.positions_mm[best].cast<double>() - m.position_mm).norm())
          best = v;
      s.vertex.push_back(best);
    }
    return s;
  }();
  return s;
}

std::vector<Eigen::Vector3d> NeutralInHead(const Mesh& mesh, const std::vector<int>& vertex) {
  const Eigen::Matrix3d R = Eigen::AngleAxisd(-0.15, Eigen::Vector3d::UnitY()).toRotationMatrix();
  std::vector<Eigen::Vector3d> out;
  for (int v : vertex) out.push_back(R * mesh.positions_mm[v].cast<double>() + Eigen::Vector3d(3, -70, -80));
  return out;
}

TEST(LayoutOnMesh, DefaultFaceUsesTheLayoutAsWritten) {
  const Scene& s = Get();
  const auto p = LayoutPositionsOnMesh(s.layout, s.face, s.face, true);
  ASSERT_EQ(p.size(), 12u);
  EXPECT_EQ(p[3], s.layout.markers[3].position_mm);
  const auto r = SuggestFromLayout(s.layout, s.layout.Names(), NeutralInHead(s.face, s.vertex), s.face, s.face, true);
  for (int i = 0; i < 12; ++i) EXPECT_EQ(*r.correspondences.VertexOf(i), s.vertex[i]) << s.layout.markers[i].name;
}

TEST(LayoutOnMesh, AnotherFaceGetsTheLayoutCarriedOntoIt) {
  const Scene& s = Get();
  Mesh big = s.face;
  for (auto& p : big.positions_mm) p = 1.12f * p + Eigen::Vector3f(0, 8, -5);
  // Markers named in another order, one unknown to the layout.
  std::vector<std::string> names = s.layout.Names();
  std::vector<int> vertex = s.vertex;
  std::swap(names[0], names[5]);
  std::swap(vertex[0], vertex[5]);
  names.push_back("extra_dot");
  vertex.push_back(vertex[8] + 3);
  const auto r = SuggestFromLayout(s.layout, names, NeutralInHead(big, vertex), big, s.face, false);
  EXPECT_NEAR(r.scale, 1.0, 0.01);  // the neutral is a rigid copy of the big face's vertices
  int exact = 0;
  double worst = 0;
  for (size_t i = 0; i < names.size(); ++i) {
    exact += *r.correspondences.VertexOf(static_cast<int>(i)) == vertex[i];
    worst = std::max(
        worst,
        static_cast<double>(
            (big.positions_mm[*r.correspondences.VertexOf(static_cast<int>(i))] - big.positions_mm[vertex[i]]).norm()));
  }
  EXPECT_GE(exact, 12);
  EXPECT_LT(worst, 1.0);
}

TEST(LayoutOnMesh, TooFewAnchorsAmongTheNamesIsAnError) {
  const Scene& s = Get();
  std::vector<std::string> names = {"brow_l", "brow_r", "cheek_l", "forehead"};
  std::vector<int> vertex = {s.vertex[4], s.vertex[5], s.vertex[6], s.vertex[0]};
  EXPECT_THROW(SuggestFromLayout(s.layout, names, NeutralInHead(s.face, vertex), s.face, s.face, true), Error);
}

}  // namespace
}  // namespace facecap::perform
