// Khronos' glTF validator on every kind of .glb facecap writes: the per-frame export, the compact
// export of the default face performing with head motion, and a character with its own
// blendshapes (0 errors, 0 warnings). Skipped
// only when npm or node is not installed (scripts/install-deps.sh --test-tools installs them).
#include "gltf_validator.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include "facecap/io/character_glb.h"
#include "facecap/io/gltf_export.h"
#include "facecap/perform/face_loading.h"
#include "test_util.h"

namespace facecap::io {
namespace {

MeshAnimation DefaultFacePerformance(const face::FaceModel& model, int frames) {
  MeshAnimation a;
  a.rest_positions_mm = model.rest().positions_mm;
  a.triangles = model.rest().triangles;
  for (int f = 0; f < frames; ++f) {
    std::vector<double> dofs = model.RestDofs();
    const double w = 0.5 + 0.5 * std::sin(0.3 * f);
    dofs[model.FindDof("zygomatic_major_l")] = 0.8 * w;
    dofs[model.FindDof("frontalis_inner_r")] = 1.0 - w;
    dofs[model.JawDof()] = 0.2 * w;
    a.times_s.push_back(f / 30.0);
    a.frames_mm.emplace_back();
    model.DeformGeometric(dofs, &a.frames_mm.back());
    a.head_rotations.emplace_back(Eigen::AngleAxisf(0.1f * static_cast<float>(w), Eigen::Vector3f::UnitY()));
    a.head_translations_mm.emplace_back(static_cast<float>(f), 0.f, 0.f);
  }
  return a;
}

class GltfValidator : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!facecap::testing::HaveNpm())
      GTEST_SKIP() << "npm/node are not installed (scripts/install-deps.sh --test-tools)";
    std::string log;
    dir_ = facecap::testing::GltfValidatorDir(&log);
    ASSERT_FALSE(dir_.empty()) << "npm could not install gltf-validator:\n" << log;
  }
  void ExpectClean(const std::string& glb) {
    const auto r = facecap::testing::ValidateGlb(dir_, glb);
    std::printf("%s: %d errors, %d warnings\n%s", glb.c_str(), r.errors, r.warnings, r.messages.c_str());
    EXPECT_EQ(r.errors, 0) << r.messages;
    EXPECT_EQ(r.warnings, 0) << r.messages;
  }
  std::string dir_;
};

TEST_F(GltfValidator, PerFrameExportIsClean) {
  const auto model = perform::LoadFaceModel();
  const std::string dir = facecap::testing::ScratchDir("gltf_validator_per_frame");
  const MeshAnimation a = DefaultFacePerformance(*model, 12);
  ExportAnimatedGlb(a, dir + "/per_frame.glb");
  ExpectClean(dir + "/per_frame.glb");
  MeshAnimation no_head = a;
  no_head.head_rotations.clear();
  no_head.head_translations_mm.clear();
  GltfExportOptions o;
  o.write_normals = false;
  o.max_keyframes = 5;
  ExportAnimatedGlb(no_head, dir + "/keys_no_normals.glb", o);
  ExpectClean(dir + "/keys_no_normals.glb");
}

TEST_F(GltfValidator, CompactExportIsClean) {
  const auto model = perform::LoadFaceModel();
  const std::string dir = facecap::testing::ScratchDir("gltf_validator_compact");
  const MeshAnimation a = DefaultFacePerformance(*model, 40);
  EXPECT_TRUE(ExportCompactGlb(a, dir + "/compact.glb").quantized);  // KHR_mesh_quantization targets
  ExpectClean(dir + "/compact.glb");
  CompactGlbOptions as_float;  // float targets (what the writer falls back to), with normal targets
  as_float.quantize_targets = false;
  as_float.write_normal_targets = true;
  EXPECT_FALSE(ExportCompactGlb(a, dir + "/compact_float.glb", as_float).quantized);
  ExpectClean(dir + "/compact_float.glb");
  CompactGlbOptions no_normals;  // quantized targets, neither rest nor target normals
  no_normals.write_normals = false;
  EXPECT_TRUE(ExportCompactGlb(a, dir + "/compact_no_normals.glb", no_normals).quantized);
  ExpectClean(dir + "/compact_no_normals.glb");
  CompactGlbOptions normal_targets;  // quantized positions, float normal targets
  normal_targets.write_normal_targets = true;
  EXPECT_TRUE(ExportCompactGlb(a, dir + "/compact_normal_targets.glb", normal_targets).quantized);
  ExpectClean(dir + "/compact_normal_targets.glb");
  MeshAnimation still = a;
  for (auto& f : still.frames_mm) f = still.rest_positions_mm;  // no components at all
  ExportCompactGlb(still, dir + "/still.glb");
  ExpectClean(dir + "/still.glb");
}

TEST_F(GltfValidator, CharacterExportIsClean) {
  const auto model = perform::LoadFaceModel();
  const std::string dir = facecap::testing::ScratchDir("gltf_validator_character");
  const perform::Character c = perform::BakeArkitCharacter(*model);
  CharacterAnimation a;
  for (int f = 0; f < 20; ++f) {
    a.times_s.push_back(f / 30.0);
    std::vector<double> w(c.target_names.size(), 0.0);
    w[f % w.size()] = 0.7;
    a.weights.push_back(w);
    a.head_rotations.emplace_back(Eigen::AngleAxisf(0.02f * f, Eigen::Vector3f::UnitX()));
    a.head_translations_mm.emplace_back(0.f, 0.f, static_cast<float>(f));
  }
  ExportCharacterGlb(c, a, dir + "/character.glb");
  ExpectClean(dir + "/character.glb");
}

}  // namespace
}  // namespace facecap::io
