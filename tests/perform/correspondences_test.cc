#include "facecap/perform/correspondences.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "facecap/core/error.h"

namespace facecap::perform {
namespace {

// A dome of vertices 2 mm apart (a stand-in face, mesh frame, mm).
std::vector<Eigen::Vector3f> Dome() {
  std::vector<Eigen::Vector3f> p;
  for (int j = -40; j <= 40; ++j)
    for (int i = -35; i <= 35; ++i) {
      const float x = 2.f * i, y = 2.f * j;
      p.emplace_back(x, y, 80.f - 0.006f * (x * x + y * y));
    }
  return p;
}

struct Scene {
  std::vector<std::string> names;
  std::vector<int> true_vertex;
  std::vector<Eigen::Vector3d> neutral_in_head, canonical;
  std::vector<int> anchors{0, 1, 2, 3};
};

Scene MakeScene(const std::vector<Eigen::Vector3f>& mesh, double canonical_error_mm, unsigned seed) {
  Scene s;
  // 12 markers on well separated vertices; the first four are anchors (forehead, eyes, nose).
  const int grid_w = 71;
  auto vid = [&](int i, int j) { return (j + 40) * grid_w + (i + 35); };
  const std::vector<std::pair<int, int>> ij = {{0, 30},   {-18, 12}, {18, 12},  {0, -2},  {-10, 22}, {10, 22},
                                               {-20, -5}, {20, -5},  {-9, -15}, {9, -15}, {0, -22},  {0, -32}};
  // head_from_mesh: a similarity (head frame mm of a subject 5 % larger, turned and shifted).
  const Eigen::Matrix3d R = Eigen::AngleAxisd(0.4, Eigen::Vector3d(0.3, 1, -0.2).normalized()).toRotationMatrix();
  const double scale = 1.05;
  const Eigen::Vector3d t(12, -30, 5);
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0, 1);
  for (size_t k = 0; k < ij.size(); ++k) {
    s.names.push_back("m" + std::to_string(k));
    const int v = vid(ij[k].first, ij[k].second);
    s.true_vertex.push_back(v);
    const Eigen::Vector3d x = mesh[v].cast<double>();
    s.neutral_in_head.push_back(scale * (R * x) + t);
    s.canonical.push_back(x + canonical_error_mm * Eigen::Vector3d(noise(rng), noise(rng), noise(rng)));
  }
  return s;
}

TEST(Correspondences, SetClearAndSharedVertices) {
  Correspondences c({"a", "b", "c"});
  EXPECT_EQ(c.AssignedCount(), 0);
  EXPECT_FALSE(c.VertexOf(1).has_value());
  EXPECT_FALSE(c.Set(0, 10).has_value());
  EXPECT_FALSE(c.Set(1, 11).has_value());
  EXPECT_EQ(c.Set(2, 10), std::optional<int>(0));  // marker 0 loses vertex 10 to marker 2
  EXPECT_FALSE(c.VertexOf(0).has_value());
  EXPECT_EQ(*c.VertexOf(2), 10);
  EXPECT_EQ(c.Pairs(), (std::vector<std::pair<int, int>>{{1, 11}, {2, 10}}));
  c.Clear(1);
  EXPECT_EQ(c.AssignedCount(), 1);
  c.ClearAll();
  EXPECT_EQ(c.AssignedCount(), 0);
  EXPECT_THROW(c.Set(3, 1), Error);
  EXPECT_THROW(c.Set(0, -1), Error);
  EXPECT_THROW(c.VertexOf(-1), Error);
}

TEST(Correspondences, JsonRoundTripAndFieldErrors) {
  Correspondences c({"brow_l", "chin"});
  c.Set(0, 42);
  const auto back = Correspondences::FromJson(nlohmann::json::parse(c.ToJson().dump()), "setup");
  EXPECT_EQ(back.marker_names(), c.marker_names());
  EXPECT_EQ(*back.VertexOf(0), 42);
  EXPECT_FALSE(back.VertexOf(1).has_value());
  auto expect = [](const nlohmann::json& j, const std::string& needle) {
    try {
      Correspondences::FromJson(j, "setup.correspondences");
      FAIL() << needle;
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    }
  };
  auto j = c.ToJson();
  j["markers"][1]["vertex"] = "x";
  expect(j, "setup.correspondences.markers[1].vertex");
  j = c.ToJson();
  j["markers"][1]["name"] = "brow_l";
  expect(j, "duplicate marker 'brow_l'");
  j = c.ToJson();
  j["markers"][1]["vertex"] = 42;
  expect(j, "already paired");
  expect(nlohmann::json::object(), "setup.correspondences.markers");
  EXPECT_THROW(c.CheckAgainstMesh(40, "mesh.obj"), Error);
  EXPECT_NO_THROW(c.CheckAgainstMesh(43, "mesh.obj"));
}

TEST(Correspondences, SuggestLandsNearTheTrueVerticesDespiteRoughCanonicalPositions) {
  const auto mesh = Dome();
  // Canonical positions off by 2 mm RMS per axis: the proposals land within a few grid steps.
  const Scene s = MakeScene(mesh, 2.0, 1);
  const auto r = SuggestCorrespondences(s.names, s.neutral_in_head, s.canonical, s.anchors, mesh);
  EXPECT_TRUE(r.correspondences.IsComplete());
  double sum = 0, worst = 0;
  for (int i = 0; i < 12; ++i) {
    const double d = (mesh[*r.correspondences.VertexOf(i)] - mesh[s.true_vertex[i]]).norm();
    sum += d;
    worst = std::max(worst, d);
  }
  std::printf("mean %.2f mm, worst %.2f mm from the true vertex; scale %.4f\n", sum / 12, worst, r.scale);
  EXPECT_LT(sum / 12, 2.5);
  EXPECT_LT(worst, 4.5);
  EXPECT_NEAR(r.scale, 1 / 1.05, 0.02);
  EXPECT_GT(r.anchor_rms_mm, 0.5);  // the anchors alone did not fit exactly
}

TEST(Correspondences, SuggestIsExactWithExactCanonicalPositions) {
  const auto mesh = Dome();
  const Scene s = MakeScene(mesh, 0.0, 5);
  const auto r = SuggestCorrespondences(s.names, s.neutral_in_head, s.canonical, s.anchors, mesh);
  for (int i = 0; i < 12; ++i) EXPECT_EQ(*r.correspondences.VertexOf(i), s.true_vertex[i]) << "marker " << i;
  EXPECT_NEAR(r.scale, 1 / 1.05, 1e-6);
  EXPECT_LT(r.rms_distance_mm, 1e-3);
}

TEST(Correspondences, AnchorsOnlyIsCloseAndMissingMarkersStayUnassigned) {
  const auto mesh = Dome();
  Scene s = MakeScene(mesh, 0.0, 2);
  s.neutral_in_head[7] = Eigen::Vector3d::Constant(std::nan(""));
  SuggestOptions opt;
  opt.fit_all_markers = false;
  const auto r = SuggestCorrespondences(s.names, s.neutral_in_head, s.canonical, s.anchors, mesh, {}, opt);
  EXPECT_EQ(r.correspondences.AssignedCount(), 11);
  EXPECT_FALSE(r.correspondences.VertexOf(7).has_value());
  EXPECT_TRUE(std::isnan(r.distance_mm[7]));
  for (int i = 0; i < 12; ++i)
    if (i != 7) EXPECT_EQ(*r.correspondences.VertexOf(i), s.true_vertex[i]);
}

TEST(Correspondences, TwoMarkersNearOneVertexGetDifferentVertices) {
  const auto mesh = Dome();
  Scene s = MakeScene(mesh, 0.0, 3);
  s.neutral_in_head[5] = s.neutral_in_head[4] + Eigen::Vector3d(0.3, 0, 0);
  const auto r =
      SuggestCorrespondences(s.names, s.neutral_in_head, s.canonical, s.anchors, mesh, {}, SuggestOptions{false});
  EXPECT_NE(*r.correspondences.VertexOf(4), *r.correspondences.VertexOf(5));
  EXPECT_LT(r.distance_mm[5], 3.0);  // the next nearest vertex, one grid step away
}

TEST(Correspondences, SuggestRejectsDegenerateAndBadInput) {
  const auto mesh = Dome();
  Scene s = MakeScene(mesh, 0.0, 4);
  EXPECT_THROW(SuggestCorrespondences(s.names, s.neutral_in_head, s.canonical, {0, 1}, mesh), Error);
  auto line = s;
  for (int a : {0, 1, 2, 3}) line.neutral_in_head[a] = Eigen::Vector3d(a, 2 * a, 0);
  try {
    SuggestCorrespondences(line.names, line.neutral_in_head, line.canonical, line.anchors, mesh);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("collinear"), std::string::npos);
  }
  auto short_canon = s.canonical;
  short_canon.pop_back();
  EXPECT_THROW(SuggestCorrespondences(s.names, s.neutral_in_head, short_canon, s.anchors, mesh), Error);
  EXPECT_THROW(SuggestCorrespondences(s.names, s.neutral_in_head, s.canonical, s.anchors, {}), Error);
  EXPECT_THROW(SuggestCorrespondences(s.names, s.neutral_in_head, s.canonical, s.anchors, mesh, {999999}), Error);
}

}  // namespace
}  // namespace facecap::perform
