// Head frame (paper's construction and rigid fit), neutral reference, layout files and fitting,
// temporal filters.
#include "facecap/tracking/head_frame.h"

#include <gtest/gtest.h>

#include <algorithm>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <numeric>
#include <random>

#include "facecap/core/error.h"
#include "facecap/tracking/layout_fit.h"
#include "facecap/tracking/neutral_reference.h"
#include "facecap/tracking/temporal_filter.h"
#include "synthetic_take.h"

namespace facecap {
namespace {

Rigid3d RandomPose(std::mt19937& rng) {
  std::uniform_real_distribution<double> a(-0.5, 0.5), t(-100, 100);
  Rigid3d p;
  p.R = RotationFromEulerXyz(a(rng), a(rng), a(rng));
  p.t_mm = Eigen::Vector3d(t(rng), t(rng), 600 + t(rng));
  return p;
}

// The paper layout's anchors: their canonical positions (the neutral, in the head frame) and names.
std::pair<std::vector<Eigen::Vector3d>, std::vector<std::string>> PaperAnchors() {
  const MarkerLayout layout = testing::PaperLayout();
  std::vector<Eigen::Vector3d> head;
  std::vector<std::string> names;
  for (int a : layout.AnchorIndices())
    head.push_back(layout.markers[a].position_mm), names.push_back(layout.markers[a].name);
  return {head, names};
}

TEST(HeadFrame, PaperConstructionIsARotationAlignedWithTheMeshFrame) {
  const MarkerLayout layout = testing::PaperLayout();
  const auto order = PaperAnchorOrder(layout);
  ASSERT_TRUE(order);
  EXPECT_EQ(layout.markers[(*order)[0]].name, "nose_base");
  EXPECT_EQ(layout.markers[(*order)[1]].name, "eye_outer_l");
  EXPECT_EQ(layout.markers[(*order)[2]].name, "forehead");
  EXPECT_EQ(layout.markers[(*order)[3]].name, "eye_outer_r");
  std::mt19937 rng(1);
  for (int trial = 0; trial < 20; ++trial) {
    const Rigid3d camera_from_mesh = RandomPose(rng);
    std::array<Eigen::Vector3d, 4> a;
    for (int k = 0; k < 4; ++k) a[k] = camera_from_mesh * layout.markers[(*order)[k]].position_mm;
    const auto frame = HeadFrameFromFourAnchors(a[0], a[1], a[2], a[3]);
    ASSERT_TRUE(frame);
    EXPECT_NEAR(frame->R.determinant(), 1.0, 1e-12);
    EXPECT_LT((frame->R.transpose() * frame->R - Eigen::Matrix3d::Identity()).norm(), 1e-12);
    // In the mesh frame the paper's axes are +X exactly (eye to eye) and near +Y/+Z (the
    // forehead-nose line leans 5.4 degrees in this layout).
    const Eigen::Matrix3d mesh_from_head = camera_from_mesh.R.transpose() * frame->R;
    EXPECT_LT((mesh_from_head.col(0) - Eigen::Vector3d::UnitX()).norm(), 1e-9);
    EXPECT_LT(RotationAngleBetween(mesh_from_head, Eigen::Matrix3d::Identity()), 10 * M_PI / 180);
    // The frame moves with the head: the same construction in another pose differs by exactly that motion.
  }
  // Geometry fallback when anchor names differ.
  MarkerLayout renamed = layout;
  for (auto& m : renamed.markers) m.name = "m_" + m.name;
  const auto order2 = PaperAnchorOrder(renamed);
  ASSERT_TRUE(order2);
  EXPECT_EQ(*order2, *order);
  // Degenerate: coincident eye corners.
  EXPECT_FALSE(HeadFrameFromFourAnchors({0, 0, 0}, {1, 1, 1}, {0, 1, 0}, {1, 1, 1}));
  EXPECT_FALSE(HeadFrameFromFourAnchors({0, 0, 0}, {1, 0, 0}, {2, 0, 0}, {-1, 0, 0}));  // a3-a1 parallel to r1
}

TEST(HeadFrame, RigidFitRecoversPosesAndFlagsASlidingAnchor) {
  std::mt19937 rng(2);
  const auto anchors = PaperAnchors();
  const std::vector<Eigen::Vector3d>& head = anchors.first;
  const std::vector<std::string>& names = anchors.second;
  for (int trial = 0; trial < 20; ++trial) {
    const Rigid3d truth = RandomPose(rng);
    std::vector<std::optional<Eigen::Vector3d>> now;
    for (const auto& p : head) now.push_back(truth * p);
    const auto pose = EstimateHeadPose(now, head, nullptr, names);
    ASSERT_TRUE(pose);
    EXPECT_LT(RotationAngleBetween(pose->camera_from_head.R, truth.R), 1e-6);
    EXPECT_LT((pose->camera_from_head.t_mm - truth.t_mm).norm(), 1e-9);
    EXPECT_TRUE(pose->warnings.empty());
    // One anchor missing: three are enough.
    now[2].reset();
    const auto three = EstimateHeadPose(now, head, nullptr, names);
    ASSERT_TRUE(three);
    EXPECT_LT(RotationAngleBetween(three->camera_from_head.R, truth.R), 1e-6);
    now[1].reset();
    EXPECT_FALSE(EstimateHeadPose(now, head, nullptr, names));
  }
  // The forehead slides 4 mm (skin moves with the brows): warned and left out of the fit.
  const Rigid3d truth = RandomPose(rng);
  std::vector<std::optional<Eigen::Vector3d>> now;
  for (const auto& p : head) now.push_back(truth * p);
  now[0] = *now[0] + truth.R * Eigen::Vector3d(0, 4, 0);
  const auto pose = EstimateHeadPose(now, head, nullptr, names);
  ASSERT_TRUE(pose);
  ASSERT_EQ(pose->sliding.size(), 1u);
  EXPECT_EQ(pose->sliding[0], 0);
  ASSERT_EQ(pose->warnings.size(), 1u);
  EXPECT_NE(pose->warnings[0].find("forehead"), std::string::npos);
  EXPECT_LT(RotationAngleBetween(pose->camera_from_head.R, truth.R), 1e-6);  // robust to it
  EXPECT_NEAR(pose->anchor_residual_mm[0], 4.0, 1e-6);
  // Bad input.
  EXPECT_THROW(EstimateHeadPose(now, {}, nullptr, names), Error);
  EXPECT_THROW(FitRigid({{0, 0, 0}}, {}), Error);
  EXPECT_FALSE(FitRigid({{0, 0, 0}, {1, 0, 0}, {2, 0, 0}}, {{0, 0, 0}, {1, 0, 0}, {2, 0, 0}}));  // collinear
}

// Any one anchor sliding 3-5 mm in any direction (skin over a moving muscle) is the one named and
// left out, whatever it drags the 4-anchor fit toward: the fit that leaves it out is the rigid one
// (the worst residual of the fit through all four can sit on another anchor).
TEST(HeadFrame, TheSlidingAnchorIsFoundByLeavingEachOut) {
  std::mt19937 rng(11);
  const auto anchors = PaperAnchors();
  const std::vector<Eigen::Vector3d>& head = anchors.first;
  const std::vector<std::string>& names = anchors.second;
  std::normal_distribution<double> gauss(0, 1);
  std::uniform_real_distribution<double> size_mm(3.0, 5.0);
  for (int trial = 0; trial < 200; ++trial) {
    const Rigid3d truth = RandomPose(rng);
    const int slider = trial % static_cast<int>(head.size());
    Eigen::Vector3d slide(gauss(rng), gauss(rng), gauss(rng));
    slide *= size_mm(rng) / slide.norm();
    std::vector<std::optional<Eigen::Vector3d>> now;
    for (const auto& p : head) now.push_back(truth * p);
    now[slider] = *now[slider] + truth.R * slide;
    // Without a previous pose, and with the previous pose (the truth: the head held still).
    for (const std::optional<Rigid3d>& previous : {std::optional<Rigid3d>(), std::optional<Rigid3d>(truth)}) {
      const auto pose = EstimateHeadPose(now, head, nullptr, names, {}, previous);
      ASSERT_TRUE(pose);
      ASSERT_EQ(pose->sliding.size(), 1u) << "trial " << trial;
      EXPECT_EQ(pose->sliding[0], slider)
          << "trial " << trial << ": " << names[slider] << " slid " << slide.transpose() << " mm";
      EXPECT_LT(RotationAngleBetween(pose->camera_from_head.R, truth.R), 1e-6) << "trial " << trial;
    }
  }
}

// Three anchors cannot tell the forehead riding up with the brows from the head pitching: leaving
// out the nose gives a set as rigid as leaving out the forehead. The previous frame's pose decides.
TEST(HeadFrame, APreviousPoseResolvesASlideThatLooksLikeAPitch) {
  const auto anchors = PaperAnchors();
  const std::vector<Eigen::Vector3d>& head = anchors.first;
  const std::vector<std::string>& names = anchors.second;
  const auto index = [&](const std::string& name) {
    return static_cast<int>(std::find(names.begin(), names.end(), name) - names.begin());
  };
  const int forehead = index("forehead"), nose = index("nose_base");
  ASSERT_LT(forehead, 4);
  ASSERT_LT(nose, 4);
  // The forehead moves as if its triangle with the eyes pitched 3 deg about the eyes' axis:
  // leaving out the forehead (the head held still) or the nose (the head pitched, the nose slid)
  // is equally rigid. The previous frame's pose decides, either way.
  const Eigen::Vector3d eyes_mid = 0.5 * (head[index("eye_outer_l")] + head[index("eye_outer_r")]);
  const Eigen::Matrix3d pitch = Eigen::AngleAxisd(3.0 * M_PI / 180, Eigen::Vector3d::UnitX()).toRotationMatrix();
  const Rigid3d pitched{pitch, eyes_mid - pitch * eyes_mid};
  std::vector<std::optional<Eigen::Vector3d>> now(head.begin(), head.end());
  now[forehead] = pitched * head[forehead];
  for (const Rigid3d& previous : {Rigid3d{}, pitched}) {
    const bool held_still = previous.R.isIdentity();
    const auto pose = EstimateHeadPose(now, head, nullptr, names, {}, previous);
    ASSERT_TRUE(pose);
    ASSERT_EQ(pose->sliding.size(), 1u);
    EXPECT_EQ(pose->sliding[0], held_still ? forehead : nose);
    EXPECT_LT(RotationAngleBetween(pose->camera_from_head.R, previous.R), 1e-6);
  }
}

TEST(NeutralReference, AveragesThroughHeadMotionAndGivesZeroDivergenceAtRest) {
  const MarkerLayout layout = testing::PaperLayout();
  const auto order = PaperAnchorOrder(layout);
  NeutralReference neutral(layout.size(), layout.AnchorIndices(), order, 10);
  std::mt19937 rng(4);
  std::normal_distribution<double> noise(0, 0.2);
  Rigid3d last;
  for (int f = 0; f < 10; ++f) {
    last = RandomPose(rng);
    std::vector<std::optional<Eigen::Vector3d>> p;
    for (const auto& m : layout.markers)
      p.push_back(last * m.position_mm + Eigen::Vector3d(noise(rng), noise(rng), noise(rng)));
    if (f == 3) p[5].reset();  // a non-anchor missing in one frame
    EXPECT_EQ(neutral.Add(p), f == 9);
  }
  ASSERT_TRUE(neutral.ready());
  // Neutral shape = the layout up to a rigid transform: pairwise distances agree to noise / sqrt(10).
  for (int i = 0; i < layout.size(); ++i)
    for (int j = i + 1; j < layout.size(); ++j)
      EXPECT_NEAR((neutral.neutral_in_head()[i] - neutral.neutral_in_head()[j]).norm(),
                  (layout.markers[i].position_mm - layout.markers[j].position_mm).norm(), 0.35);
  // Bad input.
  EXPECT_THROW(neutral.Add({}), Error);
  EXPECT_THROW(NeutralReference(12, {0, 1}, std::nullopt, 5), Error);
  EXPECT_THROW(NeutralReference(12, {0, 1, 2}, std::nullopt, 0), Error);
  // A first frame missing an anchor is skipped.
  NeutralReference waiting(layout.size(), layout.AnchorIndices(), order, 1);
  std::vector<std::optional<Eigen::Vector3d>> p(layout.size(), Eigen::Vector3d(1, 2, 3));
  p[layout.AnchorIndices()[0]].reset();
  EXPECT_FALSE(waiting.Add(p));
  EXPECT_EQ(waiting.frames_collected(), 0);
}

TEST(MarkerLayoutFile, ParsesValidatesAndRoundTrips) {
  const MarkerLayout layout = testing::PaperLayout();
  const nlohmann::json j = MarkerLayoutToJson(layout);
  const MarkerLayout back = MarkerLayoutFromJson(j, "mem");
  ASSERT_EQ(back.size(), 12);
  EXPECT_EQ(back.AnchorIndices(), layout.AnchorIndices());
  EXPECT_EQ(*back.IndexOf("chin"), 11);
  EXPECT_FALSE(back.IndexOf("nope"));
  // Anchor flags by name: the layout's anchors true, its other markers and unknown names false.
  const std::vector<int> anchor_indices = layout.AnchorIndices();
  const std::string anchor = layout.markers[anchor_indices[0]].name;
  const std::string plain = layout.markers[anchor_indices[0] == 0 ? 1 : 0].name;
  EXPECT_EQ(back.AnchorFlags({anchor, plain, "nope", anchor}), (std::vector<bool>{true, false, false, true}));
  EXPECT_TRUE(back.AnchorFlags({}).empty());
  auto bad = j;
  bad["markers"][1]["name"] = "forehead";
  EXPECT_THROW(MarkerLayoutFromJson(bad, "l.json"), Error);
  bad = j;
  bad["markers"][2]["position_mm"] = {1, 2};
  try {
    MarkerLayoutFromJson(bad, "l.json");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("markers[2]"), std::string::npos);
  }
  bad = j;
  for (auto& m : bad["markers"]) m["anchor"] = false;
  EXPECT_THROW(MarkerLayoutFromJson(bad, "l.json"), Error);
  EXPECT_THROW(LoadTrackingLayout("/nonexistent/layout.json"), Error);
  // A typing slip that would only show as a template that never initialises: named at load.
  const auto refused = [](const nlohmann::json& layout_json) -> std::string {
    try {
      MarkerLayoutFromJson(layout_json, "l.json");
    } catch (const Error& e) {
      return e.what();
    }
    return "accepted";
  };
  bad = j;
  bad["markers"][3]["position_mm"] = bad["markers"][0]["position_mm"];
  const std::string shared_place = refused(bad);
  EXPECT_NE(
      shared_place.find("'" + layout.markers[0].name + "' and '" + layout.markers[3].name + "' are 0.00 mm apart"),
      std::string::npos)
      << shared_place;
  bad = j;
  bad["markers"][6]["position_mm"] = {1e6, 0, 0};
  const std::string far = refused(bad);
  EXPECT_NE(far.find("marker '" + layout.markers[6].name + "' is "), std::string::npos) << far;
  EXPECT_NE(far.find("are the positions in mm?"), std::string::npos) << far;
  bad = j;
  bad["units"] = "furlongs";
  EXPECT_NE(refused(bad).find("units 'furlongs' (expected mm, cm or m)"), std::string::npos) << refused(bad);
  // A layout measured in cm or m is the same layout in mm.
  for (const auto& [units, mm_per_unit] : {std::pair<std::string, double>{"cm", 10}, {"m", 1000}, {"mm", 1}}) {
    nlohmann::json scaled = j;
    scaled["units"] = units;
    for (auto& m : scaled["markers"])
      for (auto& x : m["position_mm"]) x = x.get<double>() / mm_per_unit;
    const MarkerLayout in_mm = MarkerLayoutFromJson(scaled, "l.json");
    for (int i = 0; i < layout.size(); ++i)
      EXPECT_LT((in_mm.markers[i].position_mm - layout.markers[i].position_mm).norm(), 1e-9) << units;
  }
  // The spacing and the extent a face layout may have: at the limits, accepted.
  bad = j;
  bad["markers"][3]["position_mm"] = {bad["markers"][0]["position_mm"][0].get<double>() + kMinMarkerSpacingMm,
                                      bad["markers"][0]["position_mm"][1], bad["markers"][0]["position_mm"][2]};
  EXPECT_EQ(refused(bad), "accepted");
  // The shipped default layout, once the face module provides it.
  const std::string path = std::string(FACECAP_SOURCE_DIR) + "/assets/markers/default_12.json";
  if (std::filesystem::exists(path)) {
    const MarkerLayout def = LoadDefaultTrackingLayout();
    EXPECT_EQ(def.size(), 12);
    EXPECT_EQ(def.AnchorIndices().size(), 4u);
    EXPECT_TRUE(PaperAnchorOrder(def).has_value());
  }
}

TEST(LayoutFit, LabelsShuffledPointsOfARotatedScaledFace) {
  const MarkerLayout layout = testing::PaperLayout();
  std::mt19937 rng(8);
  std::normal_distribution<double> noise(0, 1.5);
  const Eigen::Matrix3d facing = Eigen::Vector3d(1, -1, -1).asDiagonal();
  for (double yaw : {-25.0, 0.0, 30.0}) {
    const Eigen::Matrix3d R = facing *
                              Eigen::AngleAxisd(yaw * M_PI / 180, Eigen::Vector3d::UnitY()).toRotationMatrix() *
                              Eigen::AngleAxisd(0.15, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    std::vector<int> perm(12);
    std::iota(perm.begin(), perm.end(), 0);
    std::shuffle(perm.begin(), perm.end(), rng);
    std::vector<Eigen::Vector3d> pts(12);
    for (int i = 0; i < 12; ++i)
      pts[perm[i]] = 1.1 * R * layout.markers[i].position_mm + Eigen::Vector3d(10, -5, 700) +
                     Eigen::Vector3d(noise(rng), noise(rng), noise(rng));
    const auto fit = FitLayoutToPoints(layout, pts);
    ASSERT_TRUE(fit) << yaw;
    for (int i = 0; i < 12; ++i) EXPECT_EQ(fit->point_of_marker[i], perm[i]) << layout.markers[i].name;
    EXPECT_NEAR(fit->scale, 1.1, 0.03);
    EXPECT_LT(fit->rms_mm, 3.0);
  }
  // A random cloud is not a face.
  std::uniform_real_distribution<double> u(-80, 80);
  std::vector<Eigen::Vector3d> cloud(12);
  for (auto& p : cloud) p = Eigen::Vector3d(u(rng), u(rng), 700 + u(rng));
  EXPECT_FALSE(FitLayoutToPoints(layout, cloud));
  EXPECT_THROW(FitLayoutToPoints(layout, std::vector<Eigen::Vector3d>(5)), Error);
}

TEST(TemporalFilter, Mean3AndOneEuroTradeJitterForLag) {
  std::mt19937 rng(9);
  std::normal_distribution<double> noise(0, 0.5);
  FilterSettings none, mean3, euro;
  none.kind = FilterKind::kNone;
  mean3.kind = FilterKind::kMean3;  // (the default is now the live One Euro, issue 11)
  euro.kind = FilterKind::kOneEuro;
  PointFilter fn(none), fm(mean3), fe(euro);
  double jn = 0, jm = 0, je = 0;
  for (int f = 0; f < 300; ++f) {  // at rest: jitter
    const Eigen::Vector3d x(noise(rng), noise(rng), 600 + noise(rng));
    const double t = f / 30.0;
    const Eigen::Vector3d truth(0, 0, 600);
    const auto a = fn.Update(x, t), b = fm.Update(x, t), c = fe.Update(x, t);
    if (f >= 10) jn += (a - truth).squaredNorm(), jm += (b - truth).squaredNorm(), je += (c - truth).squaredNorm();
  }
  EXPECT_NEAR(jm / jn, 1.0 / 3.0, 0.08);  // a 3-frame mean divides the noise variance by 3
  // One Euro at rest: smoothing (the face-tuned default, beta 1.0 per mm/s, opens up at this 0.5 mm
  // noise more than the former beta 0.05 did, which gave < 0.25; issue 11 trades it for lag).
  EXPECT_LT(je, 0.5 * jn);
  // In motion at 300 mm/s: One Euro lags less than its at-rest cutoff alone would.
  FilterSettings slow = euro;
  slow.beta = 0;
  PointFilter fe2(euro), fs(slow);
  double lag_e = 0, lag_s = 0;
  for (int f = 0; f < 60; ++f) {
    const double t = f / 30.0;
    const Eigen::Vector3d x(300 * t, 0, 600);
    lag_e = (fe2.Update(x, t) - x).norm();
    lag_s = (fs.Update(x, t) - x).norm();
  }
  EXPECT_LT(lag_e, 0.3 * lag_s);
  // Settings round trip and bad input.
  euro.beta = 0.2;
  const FilterSettings back = FilterSettings::FromJson(euro.ToJson(), "setup.json");
  EXPECT_EQ(back.kind, FilterKind::kOneEuro);
  EXPECT_DOUBLE_EQ(back.beta, 0.2);
  EXPECT_THROW(FilterSettings::FromJson({{"kind", "kalman"}}, "setup.json"), Error);
  EXPECT_THROW(FilterSettings::FromJson({{"min_cutoff_hz", -1}}, "setup.json"), Error);
  EXPECT_THROW(FilterKindFromName("median"), Error);
  // A time that does not increase restarts the filter instead of dividing by zero.
  PointFilter again(euro);
  again.Update({1, 1, 1}, 1.0);
  EXPECT_TRUE(again.Update({5, 5, 5}, 1.0).isApprox(Eigen::Vector3d(5, 5, 5)));
}

}  // namespace
}  // namespace facecap
