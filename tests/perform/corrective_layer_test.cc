#include "facecap/perform/corrective_layer.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "facecap/core/error.h"

namespace facecap::perform {
namespace {

// A flat sheet of n x n vertices, `step_mm` apart, with a slit (no triangles) between rows
// slit_row and slit_row + 1 for columns [slit_from, slit_to): a mouth.
Mesh Sheet(int n, float step_mm, int slit_row = -1, int slit_from = 0, int slit_to = 0) {
  Mesh m;
  for (int r = 0; r < n; ++r)
    for (int c = 0; c < n; ++c) m.positions_mm.emplace_back(c * step_mm, r * step_mm, 0.f);
  for (int r = 0; r + 1 < n; ++r)
    for (int c = 0; c + 1 < n; ++c) {
      if (r == slit_row && c >= slit_from && c < slit_to) continue;
      const int a = r * n + c, b = a + 1, d = a + n, e = d + 1;
      m.triangles.emplace_back(a, b, e);
      m.triangles.emplace_back(a, e, d);
    }
  return m;
}

TEST(CorrectiveLayer, PassesThroughItsMarkersAndFadesToZero) {
  for (unsigned seed : {1u, 2u, 3u}) {
    const Mesh sheet = Sheet(61, 2.f);  // 120 x 120 mm
    std::mt19937 rng(seed);
    std::uniform_int_distribution<int> cell(10, 50);
    std::vector<int> markers;
    for (int k = 0; k < 6; ++k) markers.push_back(cell(rng) * 61 + cell(rng));
    std::sort(markers.begin(), markers.end());
    markers.erase(std::unique(markers.begin(), markers.end()), markers.end());
    CorrectiveOptions o;
    o.radius_mm = 30;
    o.regularisation = 0;
    const CorrectiveLayer layer(sheet, markers, o);
    std::normal_distribution<double> n(0, 2.0);
    std::vector<Eigen::Vector3d> residual;
    for (size_t j = 0; j < markers.size(); ++j) residual.emplace_back(n(rng), n(rng), n(rng));
    std::vector<Eigen::Vector3f> p = sheet.positions_mm;
    layer.Apply(residual, std::vector<bool>(markers.size(), true), &p);
    double largest = 0;
    for (const auto& r : residual) largest = std::max(largest, r.norm());
    for (size_t j = 0; j < markers.size(); ++j) {
      const Eigen::Vector3d moved = (p[markers[j]] - sheet.positions_mm[markers[j]]).cast<double>();
      // Exact at the markers (up to the bound, which only bites where weights overshoot).
      EXPECT_LT((moved - residual[j]).norm(), 1e-3 + 0.0 * largest) << "seed " << seed << " marker " << j;
    }
    for (int v = 0; v < sheet.VertexCount(); ++v) {
      const float moved = (p[v] - sheet.positions_mm[v]).norm();
      EXPECT_LE(moved, largest + 1e-4);
      double nearest = 1e9;
      for (int m : markers) nearest = std::min(nearest, double((sheet.positions_mm[v] - sheet.positions_mm[m]).norm()));
      if (nearest > o.radius_mm + 1e-3) {
        EXPECT_EQ(moved, 0.f) << "vertex " << v << " is " << nearest << " mm from every marker";
      }
    }
  }
}

TEST(CorrectiveLayer, SurfaceDistanceKeepsTheLipsApart) {
  // A slit across the middle: a marker just below it must not drag the vertex just above it.
  const int n = 41;
  const Mesh sheet = Sheet(n, 1.f, 20, 5, 36);
  const int below = 20 * n + 20, above = 21 * n + 20;
  CorrectiveOptions o;
  o.radius_mm = 12;
  const CorrectiveLayer layer(sheet, {below}, o);
  std::vector<Eigen::Vector3f> p = sheet.positions_mm;
  layer.Apply({Eigen::Vector3d(0, -5, 0)}, {true}, &p);
  EXPECT_NEAR(p[below].y() - sheet.positions_mm[below].y(), -5.0, 0.01);
  EXPECT_EQ((p[above] - sheet.positions_mm[above]).norm(), 0.f);  // 1 mm away in space, > 12 mm around the slit
  EXPECT_LT((p[below - n] - sheet.positions_mm[below - n]).norm(), 5.0f);
  EXPECT_GT((p[below - n] - sheet.positions_mm[below - n]).norm(), 2.0f);
}

TEST(CorrectiveLayer, UnusedMarkersAndNoneKindChangeNothing) {
  const Mesh sheet = Sheet(21, 2.f);
  const CorrectiveLayer layer(sheet, {50, 200, -1});
  std::vector<Eigen::Vector3f> p = sheet.positions_mm;
  layer.Apply({Eigen::Vector3d(1, 2, 3), Eigen::Vector3d::Constant(NAN), Eigen::Vector3d(9, 9, 9)}, {false, true, true},
              &p);
  for (int v = 0; v < sheet.VertexCount(); ++v) EXPECT_EQ(p[v], sheet.positions_mm[v]);
  CorrectiveOptions none;
  none.kind = CorrectiveKind::kNone;
  const CorrectiveLayer off(sheet, {50, 200}, none);
  off.Apply({Eigen::Vector3d(1, 2, 3), Eigen::Vector3d(1, 0, 0)}, {true, true}, &p);
  for (int v = 0; v < sheet.VertexCount(); ++v) EXPECT_EQ(p[v], sheet.positions_mm[v]);
  EXPECT_EQ(off.SupportedVertexCount(), 0);
}

// The muscles' trust (issue 12, session 5): gamma = 1 up to trust_full_below, min_muscle_weight from
// trust_none_above, linear between.
TEST(CorrectiveLayer, MuscleWeightFollowsHowWellTheMusclesExplainTheMarkers) {
  CorrectiveOptions o;
  o.min_muscle_weight = 0.2;
  o.trust_full_below = 0.2;
  o.trust_none_above = 0.4;
  EXPECT_EQ(o.MuscleWeight(0.0), 1.0);
  EXPECT_EQ(o.MuscleWeight(0.2), 1.0);
  EXPECT_NEAR(o.MuscleWeight(0.3), 0.6, 1e-12);
  EXPECT_EQ(o.MuscleWeight(0.4), 0.2);
  EXPECT_EQ(o.MuscleWeight(5.0), 0.2);
  EXPECT_EQ(o.MuscleWeight(NAN), 1.0);  // nothing moved: keep the muscles
  for (double q = 0; q < 1; q += 0.01) EXPECT_GE(o.MuscleWeight(q), o.MuscleWeight(q + 0.01));
  o.min_muscle_weight = 1.0;  // off: session 4's layer
  EXPECT_EQ(o.MuscleWeight(3.0), 1.0);
  std::string why;
  CorrectiveOptions bad = o;
  bad.min_muscle_weight = 1.5;
  EXPECT_FALSE(bad.IsValid(&why));
  EXPECT_NE(why.find("min_muscle_weight"), std::string::npos);
  bad = o;
  bad.trust_none_above = bad.trust_full_below;
  EXPECT_FALSE(bad.IsValid(&why));
  bad = o;
  bad.trust_full_below = -0.1;
  EXPECT_FALSE(bad.IsValid(&why));
  EXPECT_THROW(CorrectiveLayer(Sheet(5, 1.f), {1}, bad), Error);
}

// Session 7: the untrusted motion's thin-plate share. A dome (the markers then span 3-D, which the
// thin plate's affine part needs): a translation of every marker moves every vertex by it under the
// thin plate, where the compact surface RBF leaves the far ones still; both interpolate the markers.
Mesh Dome(int n, float step_mm) {
  Mesh m = Sheet(n, step_mm);
  const float c = 0.5f * (n - 1) * step_mm;
  for (auto& p : m.positions_mm) p.z() = -0.004f * ((p.x() - c) * (p.x() - c) + (p.y() - c) * (p.y() - c));
  return m;
}

TEST(CorrectiveLayer, PlateShareSpreadsTheMotionLikeAThinPlate) {
  const Mesh dome = Dome(41, 3.f);  // 120 x 120 mm
  for (unsigned seed : {1u, 2u, 3u}) {
    std::mt19937 rng(seed);
    std::uniform_int_distribution<int> cell(8, 32);
    std::vector<int> markers;
    while (markers.size() < 8) {
      const int v = cell(rng) * 41 + cell(rng);
      if (std::find(markers.begin(), markers.end(), v) == markers.end()) markers.push_back(v);
    }
    CorrectiveOptions o;
    o.radius_mm = 30;
    o.regularisation = 0;
    o.plate_share = 0;
    const CorrectiveLayer surface(dome, markers, o);
    o.plate_share = 1;
    CorrectiveLayer plate(dome, markers, o);
    const std::vector<bool> all(markers.size(), true);
    const std::vector<Eigen::Vector3d> shift(markers.size(), Eigen::Vector3d(1.0, -2.0, 0.5));
    const std::vector<Eigen::Vector3f> by_surface = surface.MotionField(shift, all),
                                       by_plate = plate.MotionField(shift, all);
    const std::vector<Eigen::Vector3f> field = surface.Field(shift, all);
    int far_still = 0;
    for (int v = 0; v < dome.VertexCount(); ++v) {
      EXPECT_LT((by_surface[v] - field[v]).norm(), 1e-6f);  // share 0: the surface RBF alone
      EXPECT_LT((by_plate[v] - Eigen::Vector3f(1.f, -2.f, 0.5f)).norm(), 1e-3f) << "seed " << seed << " vertex " << v;
      far_still += by_surface[v].norm() == 0.f;
    }
    EXPECT_GT(far_still, 0);
    // Random motions: exact at the markers, bounded by the largest.
    std::normal_distribution<double> n(0, 2.0);
    std::vector<Eigen::Vector3d> motion;
    double largest = 0;
    for (size_t j = 0; j < markers.size(); ++j) {
      motion.emplace_back(n(rng), n(rng), n(rng));
      largest = std::max(largest, motion.back().norm());
    }
    const std::vector<Eigen::Vector3f> spread = plate.MotionField(motion, all);
    for (size_t j = 0; j < markers.size(); ++j)
      EXPECT_LT((spread[markers[j]].cast<double>() - motion[j]).norm(), 1e-3) << "seed " << seed << " marker " << j;
    for (const auto& c : spread) EXPECT_LE(c.norm(), largest + 1e-4);
    // A mask of 0 on the lower half keeps the surface RBF there and the plate above.
    std::vector<float> mask(dome.VertexCount());
    for (int v = 0; v < dome.VertexCount(); ++v) mask[v] = v < dome.VertexCount() / 2 ? 0.f : 1.f;
    plate.SetPlateMask(mask);
    const std::vector<Eigen::Vector3f> masked = plate.MotionField(motion, all),
                                       surface_only = surface.Field(motion, all);
    for (int v = 0; v < dome.VertexCount(); ++v)
      EXPECT_LT((masked[v] - (v < dome.VertexCount() / 2 ? surface_only[v] : spread[v])).norm(), 1e-5f);
    // Fewer than 5 used markers: no thin plate (its affine part takes 4), the surface RBF alone.
    std::vector<bool> four(markers.size(), false);
    for (int j = 0; j < 4; ++j) four[j] = true;
    const std::vector<Eigen::Vector3f> few = plate.MotionField(motion, four), few_surface = surface.Field(motion, four);
    for (int v = 0; v < dome.VertexCount(); ++v) EXPECT_LT((few[v] - few_surface[v]).norm(), 1e-6f);
  }
  // A flat sheet: the markers are coplanar, so the surface RBF alone.
  const Mesh sheet = Sheet(21, 3.f);
  CorrectiveOptions o;
  o.plate_share = 1;
  const CorrectiveLayer flat(sheet, {44, 50, 56, 200, 210, 350, 356}, o),
      flat_surface(sheet, {44, 50, 56, 200, 210, 350, 356});
  const std::vector<Eigen::Vector3d> up(7, Eigen::Vector3d(0, 0, 1));
  const std::vector<bool> all(7, true);
  EXPECT_EQ(flat.MotionField(up, all), flat_surface.Field(up, all));
  // Bad input.
  CorrectiveOptions bad;
  std::string why;
  for (double share : {-0.1, 1.5, double(NAN)}) {
    bad.plate_share = share;
    EXPECT_FALSE(bad.IsValid(&why)) << share;
    EXPECT_NE(why.find("plate_share"), std::string::npos);
  }
  CorrectiveLayer layer(dome, {100, 400, 800, 1000, 1200});
  EXPECT_THROW(layer.SetPlateMask(std::vector<float>(5, 1.f)), Error);
  EXPECT_THROW(layer.MotionField({Eigen::Vector3d::Zero()}, {true}), Error);
  layer.SetPlateMask({});  // empty: 1 everywhere
}

TEST(CorrectiveLayer, BadInputThrows) {
  const Mesh sheet = Sheet(5, 1.f);
  CorrectiveOptions bad;
  bad.radius_mm = 0;
  EXPECT_THROW(CorrectiveLayer(sheet, {1}, bad), Error);
  EXPECT_THROW(CorrectiveLayer(sheet, {25}), Error);
  EXPECT_THROW(CorrectiveLayer(Mesh{}, {0}), Error);
  const CorrectiveLayer layer(sheet, {1, 2});
  std::vector<Eigen::Vector3f> p = sheet.positions_mm;
  EXPECT_THROW(layer.Apply({Eigen::Vector3d::Zero()}, {true}, &p), Error);
  std::vector<Eigen::Vector3f> short_positions(3);
  EXPECT_THROW(layer.Apply({Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()}, {true, true}, &short_positions), Error);
  EXPECT_EQ(ParseCorrectiveKind("surface"), CorrectiveKind::kSurface);
  EXPECT_EQ(ParseCorrectiveKind("none"), CorrectiveKind::kNone);
  EXPECT_FALSE(ParseCorrectiveKind("geodesic"));
  EXPECT_THROW(SurfaceDistancesFrom(sheet, 99, 10), Error);
}

}  // namespace
}  // namespace facecap::perform
