#include "facecap/core/mesh.h"

#include <gtest/gtest.h>

namespace facecap {
namespace {

// A closed, outward-facing tetrahedron.
Mesh Tetrahedron() {
  Mesh m;
  m.positions_mm = {{0, 0, 0}, {10, 0, 0}, {0, 10, 0}, {0, 0, 10}};
  m.triangles = {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}};
  return m;
}

TEST(AnalyseTopology, ClosedTetrahedronIsManifoldAndConsistent) {
  const TopologyReport r = AnalyseTopology(Tetrahedron());
  EXPECT_EQ(r.edge_count, 6);
  EXPECT_EQ(r.boundary_edges, 0);
  EXPECT_TRUE(r.IsManifold());
  EXPECT_TRUE(r.IsConsistentlyOriented());
}

TEST(AnalyseTopology, FindsFlippedAndNonManifoldEdges) {
  Mesh flipped = Tetrahedron();
  std::swap(flipped.triangles[3][1], flipped.triangles[3][2]);
  EXPECT_EQ(AnalyseTopology(flipped).inconsistent_edges, 3);
  Mesh fin = Tetrahedron();
  fin.positions_mm.emplace_back(5, 5, -5);
  fin.triangles.emplace_back(0, 1, 4);  // a third triangle on edge 0-1
  EXPECT_EQ(AnalyseTopology(fin).non_manifold_edges, 1);
  Mesh open = Tetrahedron();
  open.triangles.pop_back();
  EXPECT_EQ(AnalyseTopology(open).boundary_edges, 3);
  EXPECT_EQ(AnalyseTopology(Mesh{}).edge_count, 0);
}

TEST(ComputeVertexNormals, PointOutwardAndHandleIsolatedVertices) {
  Mesh m = Tetrahedron();
  m.positions_mm.emplace_back(50, 50, 50);  // on no triangle
  const auto normals = ComputeVertexNormals(m);
  ASSERT_EQ(normals.size(), 5u);
  const Eigen::Vector3f centre(2.5f, 2.5f, 2.5f);
  for (int i = 0; i < 4; ++i) {
    EXPECT_NEAR(normals[i].norm(), 1.f, 1e-5f);
    EXPECT_GT(normals[i].dot(m.positions_mm[i] - centre), 0.f) << i;
  }
  EXPECT_EQ(normals[4], Eigen::Vector3f::UnitZ());
}

TEST(ComputeBounds, EmptyAndNormal) {
  EXPECT_EQ(ComputeBounds({}).Size(), Eigen::Vector3f::Zero());
  const Bounds b = ComputeBounds(Tetrahedron().positions_mm);
  EXPECT_EQ(b.min, Eigen::Vector3f::Zero());
  EXPECT_EQ(b.max, Eigen::Vector3f(10, 10, 10));
  EXPECT_EQ(UniqueEdges(Tetrahedron().triangles).size(), 6u);
}

}  // namespace
}  // namespace facecap
