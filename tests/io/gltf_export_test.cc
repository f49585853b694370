#include "facecap/io/gltf_export.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <filesystem>
#include <fstream>

#include "facecap/core/error.h"
#include "facecap/face/expressions.h"
#include "facecap/perform/face_loading.h"

namespace facecap::io {
namespace {

std::string TmpPath(const std::string& name) {
  std::filesystem::create_directories(FACECAP_TEST_TMP);
  return std::string(FACECAP_TEST_TMP) + "/" + name;
}

// A curved 20x20 grid (a stand-in face, mm) and a non-linear motion: a rotation of the lower half
// about an x axis (a jaw) growing with time, plus a travelling bump.
MeshAnimation MakeAnimation(int frames) {
  MeshAnimation a;
  const int n = 20;
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      const float x = -60.f + 120.f * i / (n - 1), y = -80.f + 160.f * j / (n - 1);
      a.rest_positions_mm.emplace_back(x, y, 40.f - 0.004f * (x * x + y * y));
    }
  for (int j = 0; j + 1 < n; ++j)
    for (int i = 0; i + 1 < n; ++i) {
      const int v = j * n + i;
      a.triangles.emplace_back(v, v + 1, v + n + 1);
      a.triangles.emplace_back(v, v + n + 1, v + n);
    }
  for (int f = 0; f < frames; ++f) {
    const double t = f / 30.0;
    a.times_s.push_back(0.5 + t);  // does not start at 0: the export rebases to 0
    const double angle = 0.25 * std::sin(3.0 * t);
    const Eigen::Matrix3f R = Eigen::AngleAxisf(static_cast<float>(angle), Eigen::Vector3f::UnitX()).toRotationMatrix();
    std::vector<Eigen::Vector3f> p = a.rest_positions_mm;
    for (auto& v : p) {
      if (v.y() < 0) v = R * (v - Eigen::Vector3f(0, 0, -40)) + Eigen::Vector3f(0, 0, -40);
      v.z() += static_cast<float>(4.0 * std::exp(-std::pow(v.x() - 40.0 * std::sin(t), 2) / 300.0));
    }
    a.frames_mm.push_back(p);
  }
  return a;
}

double MaxError(const std::vector<Eigen::Vector3f>& a, const std::vector<Eigen::Vector3f>& b) {
  double e = 0;
  for (size_t i = 0; i < a.size(); ++i) e = std::max(e, static_cast<double>((a[i] - b[i]).norm()));
  return e;
}

TEST(GltfExport, ReadBackMatchesEveryFrameWithin0p1mm) {
  const MeshAnimation a = MakeAnimation(24);
  const std::string path = TmpPath("anim.glb");
  const GltfExportReport r = ExportAnimatedGlb(a, path);
  EXPECT_EQ(r.keyframes, 24);
  EXPECT_EQ(r.vertices, 400);
  EXPECT_NEAR(r.duration_s, 23 / 30.0, 1e-6);
  EXPECT_EQ(std::filesystem::file_size(path), r.bytes);

  const GlbAnimation g = ReadAnimatedGlb(path);
  ASSERT_EQ(g.rest_positions_mm.size(), a.rest_positions_mm.size());
  ASSERT_EQ(g.triangles.size(), a.triangles.size());
  EXPECT_EQ(g.triangles[17], a.triangles[17]);
  EXPECT_EQ(g.target_offsets_mm.size(), 24u);
  EXPECT_EQ(g.target_names.at(5), "frame_00005");
  EXPECT_EQ(g.interpolation, "LINEAR");
  EXPECT_LT(MaxError(g.rest_positions_mm, a.rest_positions_mm), 1e-3);
  for (int f : {0, 7, 13, 23}) {
    const double t = a.times_s[f] - a.times_s[0];
    EXPECT_LT(MaxError(g.PositionsAt(t), a.frames_mm[f]), 0.1) << "frame " << f;
  }
  // Between keys a player blends the neighbours linearly.
  const auto mid = g.PositionsAt(0.5 * (a.times_s[3] + a.times_s[4]) - a.times_s[0]);
  std::vector<Eigen::Vector3f> blend(mid.size());
  for (size_t i = 0; i < mid.size(); ++i) blend[i] = 0.5f * (a.frames_mm[3][i] + a.frames_mm[4][i]);
  EXPECT_LT(MaxError(mid, blend), 1e-3);
}

// The check: the default face performing (muscles and the jaw) exported, read back with
// tinygltf and compared at sampled frames with facecap's own deformation: <= 0.1 mm.
TEST(GltfExport, DefaultFacePerformanceReadBackMatchesFacecapsDeformation) {
  const auto model = perform::LoadFaceModel();
  const auto expressions =
      face::LoadExpressions(std::string(FACECAP_SOURCE_DIR) + "/assets/expressions/universal.json");
  MeshAnimation a;
  a.rest_positions_mm = model->rest().positions_mm;
  a.triangles = model->rest().triangles;
  std::vector<std::vector<double>> dofs;
  for (int f = 0; f < 12; ++f) {
    dofs.push_back(face::ExpressionDofs(model->rig(), expressions[f % expressions.size()], 0.3 + 0.05 * f));
    a.times_s.push_back(f / 30.0);
    a.frames_mm.emplace_back();
    model->DeformGeometric(dofs.back(), &a.frames_mm.back());
  }
  const std::string path = TmpPath("face.glb");
  ExportAnimatedGlb(a, path);
  const GlbAnimation g = ReadAnimatedGlb(path);
  double worst = 0;
  for (int f : {0, 3, 5, 11}) {
    std::vector<Eigen::Vector3f> own;
    model->DeformGeometric(dofs[f], &own);
    worst = std::max(worst, MaxError(g.PositionsAt(f / 30.0), own));
  }
  std::printf("default face: worst vertex difference %.5f mm\n", worst);
  EXPECT_LE(worst, 0.1);
}

TEST(GltfExport, SubsampledKeysAreExactAtKeysAndCloseBetween) {
  const MeshAnimation a = MakeAnimation(61);
  const std::string path = TmpPath("anim_keys.glb");
  GltfExportOptions opt;
  opt.max_keyframes = 13;  // every 5th frame
  opt.write_normals = false;
  const GltfExportReport r = ExportAnimatedGlb(a, path, opt);
  EXPECT_EQ(r.keyframes, 13);
  const GlbAnimation g = ReadAnimatedGlb(path);
  for (int f : {0, 5, 30, 60}) EXPECT_LT(MaxError(g.PositionsAt(a.times_s[f] - a.times_s[0]), a.frames_mm[f]), 0.1);
  // A frame between keys differs from the truth by the linear-interpolation error only (< 1 mm here).
  const double between = MaxError(g.PositionsAt(a.times_s[32] - a.times_s[0]), a.frames_mm[32]);
  EXPECT_LT(between, 1.0);
  EXPECT_GT(between, 1e-4);
}

TEST(GltfExport, SingleFrameAndClampingOutsideTheRange) {
  const MeshAnimation a = MakeAnimation(1);
  const std::string path = TmpPath("one.glb");
  ExportAnimatedGlb(a, path);
  const GlbAnimation g = ReadAnimatedGlb(path);
  EXPECT_LT(MaxError(g.PositionsAt(-1.0), a.frames_mm[0]), 0.1);
  EXPECT_LT(MaxError(g.PositionsAt(10.0), a.frames_mm[0]), 0.1);
}

TEST(GltfExport, RejectsBadInputWithAMessage) {
  const std::string path = TmpPath("bad.glb");
  auto expect = [&](const MeshAnimation& a, const std::string& needle) {
    try {
      ExportAnimatedGlb(a, path);
      FAIL() << "expected " << needle;
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    }
  };
  MeshAnimation a = MakeAnimation(3);
  auto b = a;
  b.frames_mm[1].pop_back();
  expect(b, "frame 1 has 399 vertices");
  auto c = a;
  c.times_s[2] = c.times_s[1];
  expect(c, "times must increase");
  auto d = a;
  d.triangles[4](1) = 999;
  expect(d, "triangle 4 refers to vertex 999");
  auto e = a;
  e.frames_mm[2][10].x() = std::nanf("");
  expect(e, "frame 2 vertex 10");
  auto f = a;
  f.frames_mm.clear();
  f.times_s.clear();
  expect(f, "no frames");
  EXPECT_THROW(ExportAnimatedGlb(a, "/nonexistent_dir/x.glb"), Error);
  GltfExportOptions bad;
  bad.max_keyframes = -2;
  EXPECT_THROW(ExportAnimatedGlb(a, path, bad), Error);
  // Reading garbage names the file.
  const std::string junk = TmpPath("junk.glb");
  std::ofstream(junk) << "not a gltf";
  try {
    ReadAnimatedGlb(junk);
    FAIL();
  } catch (const Error& err) {
    EXPECT_NE(std::string(err.what()).find("junk.glb"), std::string::npos);
  }
  EXPECT_THROW(ReadAnimatedGlb(TmpPath("missing.glb")), Error);
}

}  // namespace
}  // namespace facecap::io
