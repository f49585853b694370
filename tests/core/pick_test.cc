#include "facecap/core/pick.h"

#include <gtest/gtest.h>

namespace facecap {
namespace {

// Two parallel unit squares (z = 0 and z = -10), 10 mm cells, facing +Z.
Mesh TwoLayers() {
  Mesh m;
  for (int layer = 0; layer < 2; ++layer) {
    const int base = m.VertexCount();
    for (int y = 0; y <= 4; ++y)
      for (int x = 0; x <= 4; ++x) m.positions_mm.emplace_back(10.f * x, 10.f * y, -10.f * layer);
    for (int y = 0; y < 4; ++y)
      for (int x = 0; x < 4; ++x) {
        const int a = base + y * 5 + x;
        m.triangles.emplace_back(a, a + 1, a + 6);
        m.triangles.emplace_back(a, a + 6, a + 5);
      }
  }
  return m;
}

TEST(PickVertex, RayThroughAVertexSelectsIt) {
  const Mesh m = TwoLayers();
  const int vertex = 2 * 5 + 3;  // (30, 20, 0)
  const auto hit =
      PickVertex(m.positions_mm, m.triangles, Eigen::Vector3f(30.f, 20.f, 500.f), Eigen::Vector3f(0, 0, -1));
  ASSERT_TRUE(hit.has_value());
  EXPECT_EQ(hit->vertex, vertex);
  EXPECT_NEAR(hit->distance_mm, 500.f, 1e-3f);
}

TEST(PickVertex, NearestSurfaceWinsAndNearestCornerIsChosen) {
  const Mesh m = TwoLayers();
  // From below (behind both layers) the back layer is hit first; 4 mm off vertex (10, 10).
  const auto hit = PickVertex(m.positions_mm, m.triangles, Eigen::Vector3f(12.f, 11.f, -100.f),
                              Eigen::Vector3f(0, 0, 3));  // not unit on purpose
  ASSERT_TRUE(hit.has_value());
  EXPECT_EQ(hit->vertex, 25 + 1 * 5 + 1);
  EXPECT_NEAR(hit->point_mm.z(), -10.f, 1e-4f);
  // An oblique ray.
  const Eigen::Vector3f target(39.f, 38.5f, 0.f), origin(0.f, 0.f, 300.f);
  const auto oblique = PickVertex(m.positions_mm, m.triangles, origin, target - origin);
  ASSERT_TRUE(oblique.has_value());
  EXPECT_EQ(oblique->vertex, 4 * 5 + 4);
}

TEST(PickVertex, MissesAndDegenerateRaysSelectNothing) {
  const Mesh m = TwoLayers();
  EXPECT_FALSE(PickVertex(m.positions_mm, m.triangles, Eigen::Vector3f(80, 80, 100), Eigen::Vector3f(0, 0, -1)));
  EXPECT_FALSE(PickVertex(m.positions_mm, m.triangles, Eigen::Vector3f(20, 20, 100), Eigen::Vector3f(0, 0, 1)));
  EXPECT_FALSE(PickVertex(m.positions_mm, m.triangles, Eigen::Vector3f(20, 20, 100), Eigen::Vector3f::Zero()));
  // A ray in the plane of the surface (parallel to every triangle) hits nothing.
  EXPECT_FALSE(PickVertex(m.positions_mm, m.triangles, Eigen::Vector3f(-10, 20, 5), Eigen::Vector3f(1, 0, 0)));
  EXPECT_FALSE(PickVertex({}, {}, Eigen::Vector3f::Zero(), Eigen::Vector3f(0, 0, -1)));
}

}  // namespace
}  // namespace facecap
