// The "a .glb that Blender imports and plays", checked with Blender itself: the default
// face performing (muscles and the jaw) is exported, Blender's own glTF importer loads it
// (tests/io/blender_sample_glb.py), plays the animation to sampled times, and the vertices it
// evaluates are compared with facecap's deformation (<= 0.1 mm). Skipped when Blender is absent
// (scripts/install-deps.sh installs it).
#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>

#include "facecap/face/expressions.h"
#include "facecap/io/character_glb.h"
#include "facecap/io/gltf_export.h"
#include "facecap/perform/face_loading.h"

namespace facecap::io {
namespace {

namespace fs = std::filesystem;

std::string FindBlender() {
  for (const char* dir : {"/usr/bin", "/usr/local/bin"}) {
    const fs::path p = fs::path(dir) / "blender";
    if (fs::exists(p)) return p.string();
  }
  return "";
}

struct BlenderSamples {
  std::string header;
  std::vector<std::string> names;  // the shape keys, in order
  std::vector<double> times_s;
  std::vector<std::vector<Eigen::Vector3f>> positions_mm;
};

BlenderSamples ReadSamples(const std::string& path) {
  BlenderSamples s;
  std::ifstream in(path);
  std::getline(in, s.header);
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind("names ", 0) == 0) {
      std::stringstream names(line.substr(6));
      std::string n;
      while (std::getline(names, n, ',')) s.names.push_back(n);
      continue;
    }
    if (line.rfind("time ", 0) == 0) {
      s.times_s.push_back(std::stod(line.substr(5)));
      s.positions_mm.emplace_back();
      continue;
    }
    std::istringstream row(line);
    Eigen::Vector3f p;
    if (row >> p.x() >> p.y() >> p.z() && !s.positions_mm.empty()) s.positions_mm.back().push_back(p);
  }
  return s;
}

double MaxError(const std::vector<Eigen::Vector3f>& a, const std::vector<Eigen::Vector3f>& b) {
  if (a.size() != b.size()) return INFINITY;
  double worst = 0;
  for (size_t i = 0; i < a.size(); ++i) worst = std::max(worst, double((a[i] - b[i]).norm()));
  return worst;
}

// Runs the sampling script on `glb` at `times`; ASSERTs inside fail the calling test.
void SampleInBlender(const std::string& blender, const std::string& dir, const std::string& glb,
                     const std::vector<double>& times, bool local, BlenderSamples* out) {
  std::ofstream t(dir + "/times.txt");
  for (double x : times) t << x << "\n";
  t.close();
  const std::string command = "'" + blender + "' -b --factory-startup --python '" + std::string(FACECAP_SOURCE_DIR) +
                              "/tests/io/blender_sample_glb.py' -- '" + glb + "' '" + dir + "/times.txt' '" + dir +
                              "/blender.txt'" + (local ? " local" : "") + " > '" + dir + "/blender.log' 2>&1";
  ASSERT_EQ(std::system(command.c_str()), 0) << "Blender failed; see " << dir << "/blender.log";
  *out = ReadSamples(dir + "/blender.txt");
  std::printf("blender: %s\n", out->header.c_str());
  ASSERT_EQ(out->times_s.size(), times.size()) << "log: " << dir << "/blender.log";
}

TEST(BlenderImport, BlenderPlaysTheCompactGlbWithin0p05mmAtEveryKey) {
  const std::string blender = FindBlender();
  if (blender.empty()) GTEST_SKIP() << "Blender is not installed (scripts/install-deps.sh installs it)";
  const auto model = perform::LoadFaceModel();
  MeshAnimation a;
  a.rest_positions_mm = model->rest().positions_mm;
  a.triangles = model->rest().triangles;
  for (int f = 0; f < 30; ++f) {
    std::vector<double> dofs = model->RestDofs();
    dofs[model->FindDof("zygomatic_major_l")] = 0.5 + 0.5 * std::sin(0.4 * f);
    dofs[model->FindDof("orbicularis_oris")] = 0.5 + 0.5 * std::cos(0.3 * f);
    dofs[model->FindDof("corrugator_r")] = f / 30.0;
    dofs[model->JawDof()] = 0.3 * (0.5 + 0.5 * std::sin(0.25 * f));
    a.times_s.push_back(f / 30.0);
    a.frames_mm.emplace_back();
    model->DeformGeometric(dofs, &a.frames_mm.back());
    a.head_rotations.emplace_back(Eigen::AngleAxisf(0.02f * f, Eigen::Vector3f::UnitY()));
    a.head_translations_mm.emplace_back(static_cast<float>(f), 0.f, 0.f);
  }
  const fs::path dir = fs::path(FACECAP_TEST_TMP) / "blender_compact";
  fs::remove_all(dir);
  fs::create_directories(dir);
  const CompactGlbReport r = ExportCompactGlb(a, (dir / "compact.glb").string());
  // Blender's importer lists KHR_mesh_quantization and decodes normalized sparse values; each
  // target's weights stay in [0, 1] (its slider range) with the range folded into the base.
  EXPECT_TRUE(r.quantized);
  std::vector<double> times;
  for (int f = 0; f < 30; f += 1) times.push_back(f / 30.0);
  BlenderSamples s;
  SampleInBlender(blender, dir.string(), (dir / "compact.glb").string(), times, true, &s);
  ASSERT_EQ(static_cast<int>(s.names.size()), r.components);
  double worst = 0;
  for (size_t k = 0; k < times.size(); ++k) {
    ASSERT_EQ(s.positions_mm[k].size(), a.rest_positions_mm.size());
    worst = std::max(worst, MaxError(s.positions_mm[k], a.frames_mm[k]));
  }
  std::printf("compact glb (%d components, %s targets): worst vertex Blender vs facecap over %zu keys %.5f mm\n",
              r.components, r.quantized ? "quantized" : "float", times.size(), worst);
  EXPECT_LE(worst, 0.05);
  // In the scene the head's node motion is applied too: the last key is turned and shifted.
  BlenderSamples world;
  SampleInBlender(blender, dir.string(), (dir / "compact.glb").string(), {times.back()}, false, &world);
  const Eigen::Matrix3f R = a.head_rotations.back().toRotationMatrix();
  double worst_world = 0;
  for (size_t i = 0; i < a.rest_positions_mm.size(); ++i)
    worst_world = std::max(
        worst_world,
        double((world.positions_mm[0][i] - (R * a.frames_mm.back()[i] + a.head_translations_mm.back())).norm()));
  std::printf("in the scene (head motion on the node): worst vertex %.5f mm\n", worst_world);
  EXPECT_LE(worst_world, 0.05);
}

// The take the one-minute size is measured on (tests/io/compact_glb_test.cc): every DOF on a random
// walk, so most components' weights take both signs; two seeds, 45 keys each, every key compared.
TEST(BlenderImport, BlenderPlaysACompactGlbOfEveryDofMovingWithin0p05mm) {
  const std::string blender = FindBlender();
  if (blender.empty()) GTEST_SKIP() << "Blender is not installed (scripts/install-deps.sh installs it)";
  const auto model = perform::LoadFaceModel();
  const int nd = model->DofCount();
  for (unsigned seed : {21u, 22u}) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    std::vector<double> phase(nd), speed(nd), amp(nd);
    for (int d = 0; d < nd; ++d) {
      phase[d] = 6.3 * u(rng);
      speed[d] = 1.0 + 4.0 * u(rng);
      amp[d] = u(rng) < 0.6 ? u(rng) : 0.0;
    }
    MeshAnimation a;
    a.rest_positions_mm = model->rest().positions_mm;
    a.triangles = model->rest().triangles;
    std::vector<double> times;
    for (int f = 0; f < 45; ++f) {
      std::vector<double> dofs(nd);
      for (int d = 0; d < nd; ++d)
        dofs[d] = model->DofMin(d) + amp[d] * (0.5 + 0.5 * std::sin(speed[d] * f / 30.0 + phase[d])) *
                                         (model->DofMax(d) - model->DofMin(d));
      a.times_s.push_back(f / 30.0);
      times.push_back(f / 30.0);
      a.frames_mm.emplace_back();
      model->DeformGeometric(dofs, &a.frames_mm.back());
    }
    const fs::path dir = fs::path(FACECAP_TEST_TMP) / ("blender_compact_walk_" + std::to_string(seed));
    fs::remove_all(dir);
    fs::create_directories(dir);
    const CompactGlbReport r = ExportCompactGlb(a, (dir / "compact.glb").string());
    EXPECT_TRUE(r.quantized);
    BlenderSamples s;
    SampleInBlender(blender, dir.string(), (dir / "compact.glb").string(), times, true, &s);
    ASSERT_EQ(static_cast<int>(s.names.size()), r.components);
    double worst = 0;
    for (size_t k = 0; k < times.size(); ++k) worst = std::max(worst, MaxError(s.positions_mm[k], a.frames_mm[k]));
    std::printf("seed %u: %d components, writer's worst %.5f mm, Blender vs facecap over %zu keys %.5f mm\n", seed,
                r.components, r.max_error_mm, times.size(), worst);
    EXPECT_LE(worst, 0.05);
  }
}

TEST(BlenderImport, BlenderPlaysACharactersOwnShapeKeysByName) {
  const std::string blender = FindBlender();
  if (blender.empty()) GTEST_SKIP() << "Blender is not installed (scripts/install-deps.sh installs it)";
  const auto model = perform::LoadFaceModel();
  const perform::Character c = perform::BakeArkitCharacter(*model);
  CharacterAnimation a;
  for (int f = 0; f < 10; ++f) {
    a.times_s.push_back(f / 30.0);
    std::vector<double> w(c.target_names.size(), 0.0);
    w[f % w.size()] = 0.9;
    w[(f + 3) % w.size()] = 0.3;
    a.weights.push_back(w);
  }
  const fs::path dir = fs::path(FACECAP_TEST_TMP) / "blender_character";
  fs::remove_all(dir);
  fs::create_directories(dir);
  ExportCharacterGlb(c, a, (dir / "character.glb").string());
  BlenderSamples s;
  SampleInBlender(blender, dir.string(), (dir / "character.glb").string(), {0.0, 4 / 30.0, 9 / 30.0}, true, &s);
  EXPECT_EQ(s.names, c.target_names);  // Blender's shape keys carry the character's own names
  double worst = 0;
  const int frame_of[3] = {0, 4, 9};
  for (int k = 0; k < 3; ++k)
    worst = std::max(worst, MaxError(s.positions_mm[k], c.PositionsFor(a.weights[frame_of[k]])));
  std::printf("character: worst vertex Blender vs facecap %.5f mm\n", worst);
  EXPECT_LE(worst, 0.05);
}

TEST(BlenderImport, BlenderPlaysTheDefaultFacePerformanceAsFacecapDeformsIt) {
  const std::string blender = FindBlender();
  if (blender.empty()) GTEST_SKIP() << "Blender is not installed (scripts/install-deps.sh installs it)";
  const auto model = perform::LoadFaceModel();
  const auto expressions =
      face::LoadExpressions(std::string(FACECAP_SOURCE_DIR) + "/assets/expressions/universal.json");
  MeshAnimation a;
  a.rest_positions_mm = model->rest().positions_mm;
  a.triangles = model->rest().triangles;
  for (int f = 0; f < 8; ++f) {
    std::vector<double> dofs = face::ExpressionDofs(model->rig(), expressions[f % expressions.size()], 0.4 + 0.08 * f);
    a.times_s.push_back(f / 30.0);
    a.frames_mm.emplace_back();
    model->DeformGeometric(dofs, &a.frames_mm.back());
  }
  const fs::path dir = fs::path(FACECAP_TEST_TMP) / "blender_import";
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::string glb = (dir / "face.glb").string();
  ExportAnimatedGlb(a, glb);

  // Sampled times: three keys and the middle between keys 5 and 6 (a linear blend there).
  const std::vector<double> times = {0.0, 3 / 30.0, 7 / 30.0, 5.5 / 30.0};
  std::ofstream(dir / "times.txt") << times[0] << "\n" << times[1] << "\n" << times[2] << "\n" << times[3] << "\n";
  const std::string command = "'" + blender + "' -b --factory-startup --python '" + std::string(FACECAP_SOURCE_DIR) +
                              "/tests/io/blender_sample_glb.py' -- '" + glb + "' '" + (dir / "times.txt").string() +
                              "' '" + (dir / "blender.txt").string() + "' > '" + (dir / "blender.log").string() +
                              "' 2>&1";
  ASSERT_EQ(std::system(command.c_str()), 0) << "Blender failed; see " << (dir / "blender.log").string();
  const BlenderSamples s = ReadSamples((dir / "blender.txt").string());
  std::printf("blender: %s\n", s.header.c_str());
  ASSERT_EQ(s.times_s.size(), times.size()) << "log: " << (dir / "blender.log").string();

  std::vector<std::vector<Eigen::Vector3f>> expected = {a.frames_mm[0], a.frames_mm[3], a.frames_mm[7], {}};
  for (size_t i = 0; i < a.rest_positions_mm.size(); ++i)
    expected[3].push_back(0.5f * (a.frames_mm[5][i] + a.frames_mm[6][i]));
  for (size_t k = 0; k < times.size(); ++k) {
    ASSERT_EQ(s.positions_mm[k].size(), a.rest_positions_mm.size()) << "Blender's mesh has another vertex count";
    const double worst = MaxError(s.positions_mm[k], expected[k]);
    std::printf("t = %.4f s: worst vertex difference Blender vs facecap %.5f mm\n", times[k], worst);
    EXPECT_LE(worst, 0.1) << "at t = " << times[k] << " s";
  }
  // The animation moves the face by millimetres, so agreement is not the rest pose twice.
  EXPECT_GT(MaxError(expected[1], a.rest_positions_mm), 2.0);
}

}  // namespace
}  // namespace facecap::io
