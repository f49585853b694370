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
#include <sstream>

#include "facecap/face/expressions.h"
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
  std::vector<double> times_s;
  std::vector<std::vector<Eigen::Vector3f>> positions_mm;
};

BlenderSamples ReadSamples(const std::string& path) {
  BlenderSamples s;
  std::ifstream in(path);
  std::getline(in, s.header);
  std::string line;
  while (std::getline(in, line)) {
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
