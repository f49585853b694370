// Characters in and out (io/character_glb.h): the default face baked under ARKit names written as
// a .glb with an animated weights channel and read back (names, shapes, weights); a neutral OBJ +
// shape OBJs; ICT-FaceKit's ARKit-named expressions (skipped when absent) driven by the solver;
// a glb without morph targets, duplicate and empty names fail with clear messages.
#include "facecap/io/character_glb.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>

#include "facecap/core/error.h"
#include "facecap/core/mesh_io.h"
#include "facecap/perform/face_loading.h"
#include "test_util.h"

namespace facecap::io {
namespace {

namespace fs = std::filesystem;

const perform::Character& Baked() {
  static const auto model = perform::LoadFaceModel();
  static const perform::Character c = perform::BakeArkitCharacter(*model);
  return c;
}

CharacterAnimation Ramp(const perform::Character& c, int frames) {
  CharacterAnimation a;
  for (int f = 0; f < frames; ++f) {
    a.times_s.push_back(f / 30.0);
    std::vector<double> w(c.target_names.size(), 0.0);
    w[f % w.size()] = 0.5 + 0.5 * std::sin(0.2 * f);
    a.weights.push_back(w);
    a.head_rotations.emplace_back(Eigen::AngleAxisf(0.01f * f, Eigen::Vector3f::UnitY()));
    a.head_translations_mm.emplace_back(0.f, 0.5f * f, 0.f);
  }
  return a;
}

void ExpectThrowsMentioning(const std::function<void()>& f, const std::string& text) {
  try {
    f();
    ADD_FAILURE() << "no error; expected one mentioning '" << text << "'";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(text), std::string::npos) << e.what();
  }
}

TEST(CharacterGlb, WritesItsOwnTargetsAndWeightsAndReadsThemBack) {
  const perform::Character& c = Baked();
  const std::string dir = facecap::testing::ScratchDir("character_glb");
  const CharacterAnimation a = Ramp(c, 60);
  const GltfExportReport r = ExportCharacterGlb(c, a, dir + "/char.glb");
  std::printf("character glb: %zu targets, %d frames, %.1f kB\n", c.target_names.size(), r.keyframes, r.bytes / 1e3);
  const perform::Character back = LoadCharacterGlb(dir + "/char.glb");
  EXPECT_EQ(back.target_names, c.target_names);
  double worst = 0;
  for (size_t k = 0; k < c.target_offsets_mm.size(); ++k)
    for (size_t i = 0; i < c.target_offsets_mm[k].size(); ++i)
      worst = std::max(worst, double((back.target_offsets_mm[k][i] - c.target_offsets_mm[k][i]).norm()));
  EXPECT_LT(worst, 1e-3);
  const GlbAnimation g = ReadAnimatedGlb(dir + "/char.glb");
  const auto played = g.PositionsAt(a.times_s[17]);
  const auto want = c.PositionsFor(a.weights[17]);
  double err = 0;
  for (size_t i = 0; i < want.size(); ++i) err = std::max(err, double((played[i] - want[i]).norm()));
  EXPECT_LT(err, 1e-3);
  EXPECT_LT(g.NodeRotationAt(a.times_s[30]).angularDistance(a.head_rotations[30]), 1e-5);
  // The animation itself is a few floats a frame: a longer take adds ~ (targets + 7) x 4 bytes.
  const GltfExportReport longer = ExportCharacterGlb(c, Ramp(c, 600), dir + "/char_long.glb");
  const double per_frame = (double(longer.bytes) - r.bytes) / 540.0;
  std::printf("per frame: %.0f bytes for %zu weights + head\n", per_frame, c.target_names.size());
  EXPECT_LT(per_frame, 4.0 * (c.target_names.size() + 7) + 8);
}

TEST(CharacterGlb, NeutralAndShapeObjs) {
  const perform::Character& c = Baked();
  const std::string dir = facecap::testing::ScratchDir("character_objs");
  SaveObj(c.neutral, dir + "/neutral.obj");
  std::vector<std::string> shapes;
  for (int k : {0, 3, 5}) {
    std::vector<Eigen::Vector3f> p = c.neutral.positions_mm;
    for (size_t i = 0; i < p.size(); ++i) p[i] += c.target_offsets_mm[k][i];
    fs::create_directories(dir + "/shapes");
    shapes.push_back(dir + "/shapes/" + c.target_names[k] + ".obj");
    SaveObj(p, c.neutral.triangles, shapes.back());
  }
  const perform::Character loaded = LoadCharacterObjs(dir + "/neutral.obj", ListShapeObjs(dir + "/shapes"));
  ASSERT_EQ(loaded.target_names.size(), 3u);
  for (const auto& n : loaded.target_names) EXPECT_TRUE(perform::ArkitChannelIndex(n)) << n;
  EXPECT_EQ(ListShapeObjs(shapes[0] + "," + shapes[1]).size(), 2u);
  // A shape with another vertex count, a duplicate name, no shapes.
  SaveObj(std::vector<Eigen::Vector3f>(c.neutral.positions_mm.begin(), c.neutral.positions_mm.begin() + 3),
          {Eigen::Vector3i(0, 1, 2)}, dir + "/small.obj");
  ExpectThrowsMentioning([&] { LoadCharacterObjs(dir + "/neutral.obj", {dir + "/small.obj"}); }, "small.obj");
  fs::create_directories(dir + "/other");
  fs::copy_file(shapes[0], dir + "/other/" + fs::path(shapes[0]).filename().string());
  ExpectThrowsMentioning(
      [&] {
        LoadCharacterObjs(dir + "/neutral.obj", {shapes[0], dir + "/other/" + fs::path(shapes[0]).filename().string()});
      },
      "two morph targets are named");
  ExpectThrowsMentioning([&] { LoadCharacterObjs(dir + "/neutral.obj", {}); }, "no shape");
  fs::create_directories(dir + "/empty");
  ExpectThrowsMentioning([&] { ListShapeObjs(dir + "/empty"); }, "no .obj");
}

// Replaces `from` by `to` (same length) in a file's bytes: a glb with broken names.
void Patch(const std::string& path, const std::string& from, const std::string& to) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  std::string bytes = s.str();
  const size_t at = bytes.find(from);
  ASSERT_NE(at, std::string::npos);
  bytes.replace(at, from.size(), to);
  std::ofstream(path, std::ios::binary) << bytes;
}

TEST(CharacterGlb, BadCharactersFailClearly) {
  const std::string dir = facecap::testing::ScratchDir("character_bad");
  // No morph targets: a still face's compact export.
  MeshAnimation still;
  still.rest_positions_mm = Baked().neutral.positions_mm;
  still.triangles = Baked().neutral.triangles;
  still.times_s = {0.0};
  still.frames_mm = {still.rest_positions_mm};
  ExportCompactGlb(still, dir + "/no_targets.glb");
  ExpectThrowsMentioning([&] { LoadCharacterGlb(dir + "/no_targets.glb"); }, "no morph targets");
  // Duplicate and empty names, patched into a valid file.
  perform::Character two;
  two.neutral = Baked().neutral;
  two.target_names = {"aaaa", "aaab", "zz"};
  two.target_offsets_mm = {Baked().target_offsets_mm[0], Baked().target_offsets_mm[1], Baked().target_offsets_mm[2]};
  CharacterAnimation a;
  a.times_s = {0.0};
  a.weights = {{0.0, 0.0, 0.0}};
  ExportCharacterGlb(two, a, dir + "/dup.glb");
  Patch(dir + "/dup.glb", "\"aaab\"", "\"aaaa\"");
  ExpectThrowsMentioning([&] { LoadCharacterGlb(dir + "/dup.glb"); }, "two morph targets are named 'aaaa'");
  ExportCharacterGlb(two, a, dir + "/empty.glb");
  Patch(dir + "/empty.glb", "\"zz\"", "\"\"  ");
  ExpectThrowsMentioning([&] { LoadCharacterGlb(dir + "/empty.glb"); }, "empty name");
  ExpectThrowsMentioning([&] { LoadCharacterGlb(dir + "/missing.glb"); }, "missing.glb");
  // Writer input.
  CharacterAnimation bad = a;
  bad.weights = {{0.0}};
  EXPECT_THROW(ExportCharacterGlb(two, bad, dir + "/x.glb"), Error);
  bad.weights = {{0.0, std::nan(""), 0.0}};
  EXPECT_THROW(ExportCharacterGlb(two, bad, dir + "/x.glb"), Error);
  EXPECT_THROW(ExportCharacterGlb(two, CharacterAnimation{}, dir + "/x.glb"), Error);
}

TEST(CharacterGlb, IctFaceKitExpressionsAreDrivenByName) {
  const fs::path ict = fs::path(FACECAP_SHARED_DIR) / "meshes";
  if (!fs::exists(ict / "ict_neutral.obj") || !fs::exists(ict / "ict_expressions"))
    GTEST_SKIP() << "ICT-FaceKit meshes are not in " << ict;
  const perform::Character c =
      LoadCharacterObjs((ict / "ict_neutral.obj").string(), ListShapeObjs((ict / "ict_expressions").string()));
  int named = 0;
  for (const auto& n : c.target_names) named += perform::ArkitChannelIndex(n).has_value();
  std::printf("ICT: %zu vertices, %zu shapes, %d with ARKit names\n", c.neutral.positions_mm.size(),
              c.target_names.size(), named);
  EXPECT_EQ(named, static_cast<int>(c.target_names.size()));
  // Markers: 40 vertices spread over the moving part of the face (farthest-point sampling).
  std::vector<float> motion(c.neutral.positions_mm.size(), 0.f);
  for (const auto& t : c.target_offsets_mm)
    for (size_t i = 0; i < t.size(); ++i) motion[i] = std::max(motion[i], t[i].norm());
  std::vector<int> markers = {static_cast<int>(std::max_element(motion.begin(), motion.end()) - motion.begin())};
  while (markers.size() < 40) {
    int best = -1;
    float best_d = -1;
    for (size_t i = 0; i < motion.size(); ++i) {
      if (motion[i] < 1.0f) continue;
      float d = 1e30f;
      for (int m : markers) d = std::min(d, (c.neutral.positions_mm[i] - c.neutral.positions_mm[m]).norm());
      if (d > best_d) best_d = d, best = static_cast<int>(i);
    }
    markers.push_back(best);
  }
  for (unsigned seed = 1; seed <= 3; ++seed) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> u(0, 1);
    std::vector<double> truth(c.target_names.size());
    for (double& w : truth) w = u(rng) < 0.4 ? u(rng) : 0.0;
    const auto p = c.PositionsFor(truth);
    std::vector<Eigen::Vector3d> targets;
    for (int m : markers) targets.push_back(p[m].cast<double>());
    perform::BlendshapeSolver solver(c, markers);
    const auto s = solver.Solve(targets);
    const auto got = c.PositionsFor(s.weights);
    double sum = 0;
    for (size_t i = 0; i < got.size(); ++i) sum += (got[i] - p[i]).squaredNorm();
    std::printf("ICT seed %u: marker RMS %.3f mm, mesh RMS %.3f mm\n", seed, s.rms_residual_mm,
                std::sqrt(sum / got.size()));
    EXPECT_LT(s.rms_residual_mm, 0.3);
    EXPECT_LT(std::sqrt(sum / got.size()), 0.5);
  }
  const std::string dir = facecap::testing::ScratchDir("character_ict");
  CharacterAnimation a = Ramp(c, 10);
  ExportCharacterGlb(c, a, dir + "/ict.glb");
  EXPECT_EQ(LoadCharacterGlb(dir + "/ict.glb").target_names, c.target_names);
}

// ICT's eyeBlink shapes move the lids and almost nothing else: a layout without eyelid markers
// cannot see them (the fit leaves them to whatever the eye-corner markers suggest; docs/perform.md),
// a layout with upper-lid markers drives them from the lids. Three seeds of marker noise.
TEST(CharacterGlb, IctBlinksFollowUpperLidMarkersWhenTheLayoutHasThem) {
  const fs::path ict = fs::path(FACECAP_SHARED_DIR) / "meshes";
  if (!fs::exists(ict / "ict_neutral.obj") || !fs::exists(ict / "ict_expressions"))
    GTEST_SKIP() << "ICT-FaceKit meshes are not in " << ict;
  const perform::Character c =
      LoadCharacterObjs((ict / "ict_neutral.obj").string(), ListShapeObjs((ict / "ict_expressions").string()));
  const auto index = [&](const std::string& n) {
    return static_cast<int>(std::find(c.target_names.begin(), c.target_names.end(), n) - c.target_names.begin());
  };
  const int blink_l = index("eyeBlink_L"), blink_r = index("eyeBlink_R");
  ASSERT_LT(blink_l, static_cast<int>(c.target_names.size()));
  ASSERT_LT(blink_r, static_cast<int>(c.target_names.size()));
  // 16 markers spread over the moving face, none on a lid (what the blinks move by more than 1 mm).
  std::vector<float> motion(c.neutral.positions_mm.size(), 0.f);
  std::vector<bool> lid(c.neutral.positions_mm.size(), false);
  for (size_t k = 0; k < c.target_offsets_mm.size(); ++k)
    for (size_t i = 0; i < motion.size(); ++i) {
      motion[i] = std::max(motion[i], c.target_offsets_mm[k][i].norm());
      if ((static_cast<int>(k) == blink_l || static_cast<int>(k) == blink_r) && c.target_offsets_mm[k][i].norm() > 1.f)
        lid[i] = true;
    }
  std::vector<int> markers;
  while (markers.size() < 16) {
    int best = -1;
    float best_d = -1;
    for (size_t i = 0; i < motion.size(); ++i) {
      if (motion[i] < 1.0f || lid[i]) continue;
      float d = 1e30f;
      for (int m : markers) d = std::min(d, (c.neutral.positions_mm[i] - c.neutral.positions_mm[m]).norm());
      if (d > best_d) best_d = d, best = static_cast<int>(i);
    }
    markers.push_back(best);
  }
  // The upper lids: where each blink moves the skin most.
  std::vector<int> with_lids = markers;
  for (int k : {blink_l, blink_r}) {
    const auto& t = c.target_offsets_mm[k];
    with_lids.push_back(static_cast<int>(
        std::max_element(t.begin(), t.end(), [](const auto& a, const auto& b) { return a.norm() < b.norm(); }) -
        t.begin()));
  }
  for (unsigned seed = 1; seed <= 3; ++seed) {
    std::mt19937 rng(seed);
    std::normal_distribution<double> noise(0.0, 0.1);
    std::vector<double> truth(c.target_names.size(), 0.0);
    truth[blink_l] = 0.7;
    truth[index("jawOpen")] = 0.4;
    truth[index("mouthSmile_L")] = 0.3;
    const auto p = c.PositionsFor(truth);
    auto targets = [&](const std::vector<int>& on) {
      std::vector<Eigen::Vector3d> t;
      for (int m : on) t.push_back(p[m].cast<double>() + Eigen::Vector3d(noise(rng), noise(rng), noise(rng)));
      return t;
    };
    perform::BlendshapeSolver blind(c, markers), seeing(c, with_lids);
    const auto without = blind.Solve(targets(markers));
    const auto with = seeing.Solve(targets(with_lids));
    std::printf("ICT seed %u: eyeBlink_L truth 0.70, no lid markers %.2f, upper-lid markers %.2f (eyeBlink_R %.2f)\n",
                seed, without.weights[blink_l], with.weights[blink_l], with.weights[blink_r]);
    EXPECT_NEAR(with.weights[blink_l], 0.7, 0.1) << "seed " << seed;
    EXPECT_LT(with.weights[blink_r], 0.1) << "seed " << seed;
  }
}

}  // namespace
}  // namespace facecap::io
