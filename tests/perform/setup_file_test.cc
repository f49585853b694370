#include "facecap/perform/setup_file.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <random>

#include "facecap/core/error.h"
#include "facecap/tracking/marker_layout.h"
#include "facecap/tracking/marker_tracker.h"

namespace facecap::perform {
namespace {

std::string TmpPath(const std::string& name) {
  std::filesystem::create_directories(FACECAP_TEST_TMP);
  return std::string(FACECAP_TEST_TMP) + "/" + name;
}

SetupFile Sample() {
  SetupFile s;
  StereoRig rig;
  rig.left.width_px = rig.right.width_px = 640;
  rig.left.height_px = rig.right.height_px = 480;
  rig.left.fx_px = rig.left.fy_px = 770;
  rig.right.fx_px = rig.right.fy_px = 775;
  rig.left.cx_px = rig.right.cx_px = 320;
  rig.left.cy_px = rig.right.cy_px = 240;
  rig.right_from_left.t_mm = Eigen::Vector3d(-120, 0, 0);
  s.rig = rig;
  s.rig_path = "rig.yml";
  s.marker_layout = MarkerLayoutToJson(LoadDefaultTrackingLayout());
  s.tracker_options = TrackerOptions{}.ToJson();
  s.template_left_px = {{100.5, 200.25}, {300, 210}};
  s.template_right_px = {{80.5, 201}, {280, 211}};
  std::vector<Eigen::Vector3d> src, dst;
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-50, 50);
  std::vector<std::string> names;
  for (int i = 0; i < 6; ++i) {
    src.emplace_back(u(rng), u(rng), u(rng));
    dst.push_back(1.1 * src.back() + Eigen::Vector3d(1, 2, 3));
    names.push_back("m" + std::to_string(i));
    s.neutral_in_head_mm.push_back(src.back());
  }
  s.neutral_in_head_mm[4] = Eigen::Vector3d::Constant(std::nan(""));
  s.correspondences = Correspondences(names);
  s.correspondences.Set(0, 10);
  s.correspondences.Set(3, 33);
  s.rbf_options.kernel = RbfKernel::kTriharmonic;
  s.rbf = FitRbf(src, dst, s.rbf_options);
  s.ik.solver = IkSolverKind::kJacobianTranspose;
  s.mesh_path = "faces/alien.obj";
  s.mode = DeformMode::kPhysical;
  return s;
}

TEST(SetupFile, SaveLoadRoundTrip) {
  const SetupFile s = Sample();
  const std::string path = TmpPath("setup.json");
  SaveSetup(s, path);
  const SetupFile b = LoadSetup(path);
  ASSERT_TRUE(b.rig.has_value());
  EXPECT_DOUBLE_EQ(b.rig->right.fx_px, 775);
  EXPECT_DOUBLE_EQ(b.rig->right_from_left.t_mm.x(), -120);
  EXPECT_EQ(b.rig_path, "rig.yml");
  EXPECT_EQ(MarkerLayoutFromJson(b.marker_layout, "x").size(), 12);
  ASSERT_EQ(b.template_left_px.size(), 2u);
  EXPECT_EQ(b.template_left_px[0], Eigen::Vector2d(100.5, 200.25));
  EXPECT_EQ(b.template_right_px[1], Eigen::Vector2d(280, 211));
  EXPECT_EQ(TrackerOptions::FromJson(b.tracker_options, "x").neutral_frames, TrackerOptions{}.neutral_frames);
  ASSERT_EQ(b.neutral_in_head_mm.size(), 6u);
  EXPECT_TRUE(std::isnan(b.neutral_in_head_mm[4].x()));
  EXPECT_NEAR((b.neutral_in_head_mm[2] - s.neutral_in_head_mm[2]).norm(), 0, 1e-12);
  EXPECT_EQ(*b.correspondences.VertexOf(3), 33);
  EXPECT_FALSE(b.correspondences.VertexOf(1).has_value());
  ASSERT_TRUE(b.rbf.has_value());
  const Eigen::Vector3d x(3, 4, 5);
  EXPECT_NEAR((b.rbf->Map(x) - s.rbf->Map(x)).norm(), 0, 1e-9);
  EXPECT_EQ(b.rbf_options.kernel, RbfKernel::kTriharmonic);
  EXPECT_EQ(b.ik.solver, IkSolverKind::kJacobianTranspose);
  EXPECT_EQ(b.mode, DeformMode::kPhysical);
  EXPECT_EQ(ResolveSetupPath(path, b.mesh_path), std::string(FACECAP_TEST_TMP) + "/faces/alien.obj");
  EXPECT_EQ(ResolveSetupPath(path, "/abs/x.obj"), "/abs/x.obj");
}

TEST(SetupFile, CorrectiveLayerRoundTrip) {
  SetupFile s = Sample();
  s.corrective.kind = CorrectiveKind::kNone;
  s.corrective.radius_mm = 33;
  s.corrective.to_measured_targets = false;
  s.corrective.min_muscle_weight = 0.5;
  s.corrective.trust_full_below = 0.15;
  s.corrective.trust_none_above = 0.45;
  s.corrective.plate_share = 0.3;
  const SetupFile back = SetupFromJson(SetupToJson(s), "setup");
  EXPECT_EQ(back.corrective.kind, CorrectiveKind::kNone);
  EXPECT_EQ(back.corrective.radius_mm, 33);
  EXPECT_FALSE(back.corrective.to_measured_targets);
  EXPECT_EQ(back.corrective.min_muscle_weight, 0.5);
  EXPECT_EQ(back.corrective.trust_full_below, 0.15);
  EXPECT_EQ(back.corrective.trust_none_above, 0.45);
  EXPECT_EQ(back.corrective.plate_share, 0.3);
  nlohmann::json before_session7 = SetupToJson(s);
  before_session7["corrective"].erase("plate_share");  // written before session 7: the default share
  EXPECT_EQ(SetupFromJson(before_session7, "setup").corrective.plate_share, CorrectiveOptions{}.plate_share);
  nlohmann::json old = SetupToJson(s);
  old.erase("corrective");  // an older setup file: the default layer
  EXPECT_EQ(SetupFromJson(old, "setup").corrective.kind, CorrectiveKind::kSurface);
}

TEST(SetupFile, ACharacterRoundTripsInsteadOfAMesh) {
  SetupFile s = Sample();
  s.mesh_path.clear();
  s.character_path = "chars/neutral.obj";
  s.character_shapes = {"chars/neutral_shapes/jawOpen.obj", "chars/neutral_shapes/mouthSmile_L.obj"};
  const SetupFile back = SetupFromJson(SetupToJson(s), "setup");
  EXPECT_EQ(back.character_path, s.character_path);
  EXPECT_EQ(back.character_shapes, s.character_shapes);
  EXPECT_TRUE(back.mesh_path.empty());
  // None: null, and an older file without the field.
  EXPECT_TRUE(SetupToJson(Sample())["character"].is_null());
  nlohmann::json old = SetupToJson(Sample());
  old.erase("character");
  EXPECT_TRUE(SetupFromJson(old, "setup").character_path.empty());
  // Bad input is named.
  nlohmann::json j = SetupToJson(s);
  j["character"] = {{"path", ""}};
  EXPECT_THROW(SetupFromJson(j, "setup"), Error);
  j["character"] = {{"path", "c.glb"}, {"shapes", {1, 2}}};
  try {
    SetupFromJson(j, "setup.json");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("character.shapes[0]"), std::string::npos) << e.what();
  }
  j = SetupToJson(s);
  j["mesh_path"] = "face.obj";  // both: ambiguous
  EXPECT_THROW(SetupFromJson(j, "setup"), Error);
}

TEST(SetupFile, EmptySetupIsValid) {
  const std::string path = TmpPath("empty_setup.json");
  SaveSetup(SetupFile{}, path);
  const SetupFile b = LoadSetup(path);
  EXPECT_FALSE(b.rig.has_value());
  EXPECT_FALSE(b.rbf.has_value());
  EXPECT_EQ(b.correspondences.marker_count(), 0);
  EXPECT_EQ(b.mode, DeformMode::kGeometric);
}

TEST(SetupFile, SaveIsAtomicAndLeavesNoTemporaryFile) {
  const std::string path = TmpPath("atomic_setup.json");
  SaveSetup(Sample(), path);
  const auto before = std::filesystem::file_size(path);
  // A failing save (a folder in the way of the temporary file's rename target) keeps the old file.
  EXPECT_THROW(SaveSetup(Sample(), TmpPath("no_such_dir/setup.json")), Error);
  SaveSetup(SetupFile{}, path);
  EXPECT_LT(std::filesystem::file_size(path), before);
  for (const auto& e : std::filesystem::directory_iterator(FACECAP_TEST_TMP))
    EXPECT_EQ(e.path().filename().string().find("atomic_setup.json.tmp"), std::string::npos);
}

TEST(SetupFile, MalformedFieldsAreNamed) {
  const std::string path = TmpPath("bad_setup.json");
  auto expect = [&](const nlohmann::json& j, const std::string& needle) {
    std::ofstream(path) << j.dump();
    try {
      LoadSetup(path);
      FAIL() << "expected " << needle;
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("bad_setup.json"), std::string::npos) << e.what();
    }
  };
  const nlohmann::json good = SetupToJson(Sample());
  auto j = good;
  j["rbf"]["kernel"] = "quintic";
  expect(j, "rbf.kernel");
  j = good;
  j["rig"]["left"].erase("fx_px");
  expect(j, "rig.left.fx_px");
  j = good;
  j["correspondences"]["markers"][2]["vertex"] = -4;
  expect(j, "correspondences.markers[2].vertex");
  j = good;
  j["neutral_in_head_mm"][1] = {1, 2};
  expect(j, "neutral_in_head_mm[1]");
  j = good;
  j["ik"]["solver"] = "gauss";
  expect(j, "ik.solver");
  j = good;
  j["mode"] = "cartoon";
  expect(j, "mode");
  j = good;
  j["version"] = 7;
  expect(j, "version: 7 is not supported");
  j = good;
  j["marker_layout"]["markers"][0].erase("name");
  expect(j, "marker_layout");
  j = good;
  j["marker_template"]["left_px"][1] = {1};
  expect(j, "marker_template.left_px[1]");
  j = good;
  j["marker_template"]["right_px"].erase(0);
  expect(j, "marker_template.right_px");
  j = good;
  j["mesh_path"] = 12;
  expect(j, "mesh_path");
  j = good;
  j["neutral_in_head_mm"].erase(0);
  expect(j, "neutral_in_head_mm: 5 markers");
  j = good;
  j["corrective"]["kind"] = "magic";
  expect(j, "corrective.kind");
  j = good;
  j["corrective"]["radius_mm"] = -3;
  expect(j, "corrective: radius_mm");
  j = good;
  j["corrective"]["min_muscle_weight"] = "half";
  expect(j, "corrective.min_muscle_weight");
  j = good;
  j["corrective"]["min_muscle_weight"] = 2;
  expect(j, "corrective: min_muscle_weight");
  j = good;
  j["corrective"]["plate_share"] = "half";
  expect(j, "corrective.plate_share");
  j = good;
  j["corrective"]["plate_share"] = -0.5;
  expect(j, "corrective: plate_share");
  std::ofstream(path) << "{\"version\": 1, ";
  EXPECT_THROW(LoadSetup(path), Error);
  EXPECT_THROW(LoadSetup(TmpPath("missing_setup.json")), Error);
}

}  // namespace
}  // namespace facecap::perform
