// The compact muscle-mode .glb (io/gltf_export.h, CompactGlbWriter): the default face performing
// random expressions on several seeds, streamed through the writer; read back (sparse targets
// included), every vertex of every frame is within 0.05 mm of the input, far smaller than a target
// per frame; the head's motion is on the node; degenerate and bad input.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <random>

#include "facecap/core/error.h"
#include "facecap/face/expressions.h"
#include "facecap/io/gltf_export.h"
#include "facecap/perform/face_loading.h"

namespace facecap::io {
namespace {

std::string TmpPath(const std::string& name) {
  std::filesystem::create_directories(FACECAP_TEST_TMP);
  return std::string(FACECAP_TEST_TMP) + "/" + name;
}

const face::FaceModel& Model() {
  static const auto model = perform::LoadFaceModel();
  return *model;
}

// Smoothly varying contractions (a random walk through the DOF box) and a turning head.
MeshAnimation Performance(int frames, unsigned seed) {
  const auto& model = Model();
  MeshAnimation a;
  a.rest_positions_mm = model.rest().positions_mm;
  a.triangles = model.rest().triangles;
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const int nd = model.DofCount();
  std::vector<double> phase(nd), speed(nd), amp(nd);
  for (int d = 0; d < nd; ++d) {
    phase[d] = 6.3 * u(rng);
    speed[d] = 0.5 + 2.0 * u(rng);
    amp[d] = u(rng) < 0.6 ? u(rng) : 0.0;
  }
  for (int f = 0; f < frames; ++f) {
    const double t = f / 30.0;
    std::vector<double> dofs(nd);
    for (int d = 0; d < nd; ++d) {
      const double s = 0.5 + 0.5 * std::sin(speed[d] * t + phase[d]);
      dofs[d] = model.DofMin(d) + amp[d] * s * (model.DofMax(d) - model.DofMin(d));
    }
    a.times_s.push_back(t);
    a.frames_mm.emplace_back();
    model.DeformGeometric(dofs, &a.frames_mm.back());
    a.head_rotations.emplace_back(Eigen::AngleAxisf(0.3f * std::sin(static_cast<float>(t)), Eigen::Vector3f::UnitY()));
    a.head_translations_mm.emplace_back(10.f * static_cast<float>(t), 0.f, -5.f * static_cast<float>(t));
  }
  return a;
}

double MaxError(const std::vector<Eigen::Vector3f>& a, const std::vector<Eigen::Vector3f>& b) {
  double e = 0;
  for (size_t i = 0; i < a.size(); ++i) e = std::max(e, static_cast<double>((a[i] - b[i]).norm()));
  return e;
}

TEST(CompactGlb, EveryVertexOfEveryFrameWithinTolerance) {
  for (unsigned seed : {1u, 2u, 3u}) {
    const MeshAnimation a = Performance(150, seed);
    const std::string path = TmpPath("compact_" + std::to_string(seed) + ".glb");
    const CompactGlbReport r = ExportCompactGlb(a, path);
    EXPECT_FALSE(std::filesystem::exists(path + ".frames.tmp"));
    const GlbAnimation g = ReadAnimatedGlb(path);
    ASSERT_EQ(g.rest_positions_mm.size(), a.rest_positions_mm.size());
    ASSERT_EQ(static_cast<int>(g.target_offsets_mm.size()), r.components);
    double worst = 0;
    for (size_t f = 0; f < a.frames_mm.size(); ++f)
      worst = std::max(worst, MaxError(g.PositionsAt(a.times_s[f]), a.frames_mm[f]));
    const double per_frame_bytes = 12.0 * 2 * a.rest_positions_mm.size();  // a POSITION + NORMAL target per frame
    std::printf(
        "seed %u: %d components (%d grown), %d moving of %d vertices, %.2f MB (%.1f kB/frame), "
        "worst vertex %.4f mm (writer says %.4f)\n",
        seed, r.components, r.components_grown, r.moving_vertices, r.vertices, r.bytes / 1e6,
        r.bytes / 1e3 / a.frames_mm.size(), worst, r.max_error_mm);
    EXPECT_LE(worst, 0.05);
    EXPECT_LE(r.max_error_mm, 0.05);
    EXPECT_LT(r.bytes, 0.2 * per_frame_bytes * a.frames_mm.size());
    EXPECT_GT(r.components, 3);
    EXPECT_TRUE(r.quantized);  // normalized SHORT targets (KHR_mesh_quantization), verified per frame
    // Without the animation, a player shows the base with the default weights: the rest face.
    ASSERT_EQ(g.default_weights.size(), g.target_offsets_mm.size());
    std::vector<Eigen::Vector3f> shown = g.rest_positions_mm;
    for (size_t k = 0; k < g.target_offsets_mm.size(); ++k) {
      EXPECT_GE(g.default_weights[k], 0.f);
      for (size_t i = 0; i < shown.size(); ++i) shown[i] += g.default_weights[k] * g.target_offsets_mm[k][i];
    }
    EXPECT_LE(MaxError(shown, a.rest_positions_mm), 0.05);
    // Every weight is in [0, 1] (players clamp), so one target per component is enough.
    for (float w : g.key_weights) {
      EXPECT_GE(w, 0.f);
      EXPECT_LE(w, 1.f);
    }
    // The head motion is on the node, at every frame.
    for (size_t f : {size_t(0), size_t(77), a.frames_mm.size() - 1}) {
      EXPECT_LT(g.NodeRotationAt(a.times_s[f]).angularDistance(a.head_rotations[f]), 1e-5);
      EXPECT_LT((g.NodeTranslationAt(a.times_s[f]) - a.head_translations_mm[f]).norm(), 1e-3);
    }
  }
}

TEST(CompactGlb, GrowsTheBasisForFramesTheSubsampleMissed) {
  // A subsample of two frames sees only the start and end; the verifying pass must add the rest.
  MeshAnimation a = Performance(60, 7);
  CompactGlbOptions o;
  o.subsample_frames = 2;
  const std::string path = TmpPath("compact_grown.glb");
  const CompactGlbReport r = ExportCompactGlb(a, path, o);
  EXPECT_GT(r.components_grown, 0);
  const GlbAnimation g = ReadAnimatedGlb(path);
  double worst = 0;
  for (size_t f = 0; f < a.frames_mm.size(); ++f)
    worst = std::max(worst, MaxError(g.PositionsAt(a.times_s[f]), a.frames_mm[f]));
  EXPECT_LE(worst, 0.05);
}

// A tolerance finer than the quantization step: the writer measures it and keeps float targets (no
// extension), still within tolerance; asked for float targets, it writes them (a larger file).
TEST(CompactGlb, KeepsFloatTargetsWhenQuantizingWouldExceedTheTolerance) {
  for (unsigned seed : {8u, 9u}) {
    const MeshAnimation a = Performance(20, seed);
    CompactGlbOptions fine;
    fine.tolerance_mm = 1e-4;
    const std::string path = TmpPath("compact_fine.glb");
    const CompactGlbReport r = ExportCompactGlb(a, path, fine);
    EXPECT_FALSE(r.quantized) << "seed " << seed;
    const GlbAnimation g = ReadAnimatedGlb(path);
    double worst = 0;
    for (size_t f = 0; f < a.frames_mm.size(); ++f)
      worst = std::max(worst, MaxError(g.PositionsAt(a.times_s[f]), a.frames_mm[f]));
    EXPECT_LE(worst, 1e-4) << "seed " << seed;
    CompactGlbOptions as_float;
    as_float.quantize_targets = false;
    const CompactGlbReport rf = ExportCompactGlb(a, TmpPath("compact_float.glb"), as_float);
    const CompactGlbReport rq = ExportCompactGlb(a, TmpPath("compact_quantized.glb"));
    EXPECT_FALSE(rf.quantized);
    EXPECT_TRUE(rq.quantized);
    EXPECT_EQ(rf.components, rq.components);
    EXPECT_LT(rq.bytes, rf.bytes);
    const GlbAnimation gf = ReadAnimatedGlb(TmpPath("compact_float.glb"));
    const GlbAnimation gq = ReadAnimatedGlb(TmpPath("compact_quantized.glb"));
    for (size_t f : {size_t(0), size_t(11), a.frames_mm.size() - 1}) {
      EXPECT_LE(MaxError(gf.PositionsAt(a.times_s[f]), a.frames_mm[f]), 0.05);
      EXPECT_LE(MaxError(gq.PositionsAt(a.times_s[f]), a.frames_mm[f]), 0.05);
    }
  }
}

TEST(CompactGlb, AStillFaceHasNoComponentsAndOneFrameWorks) {
  const auto& model = Model();
  MeshAnimation a;
  a.rest_positions_mm = model.rest().positions_mm;
  a.triangles = model.rest().triangles;
  for (int f = 0; f < 3; ++f) {
    a.times_s.push_back(f / 30.0);
    a.frames_mm.push_back(a.rest_positions_mm);
  }
  const std::string path = TmpPath("compact_still.glb");
  const CompactGlbReport r = ExportCompactGlb(a, path);
  EXPECT_EQ(r.components, 0);
  EXPECT_EQ(r.moving_vertices, 0);
  const GlbAnimation g = ReadAnimatedGlb(path);
  EXPECT_LT(MaxError(g.PositionsAt(0.03), a.rest_positions_mm), 1e-4);  // float metres and back
  MeshAnimation one = Performance(1, 4);
  EXPECT_LE(ExportCompactGlb(one, TmpPath("compact_one.glb")).max_error_mm, 0.05);
}

TEST(CompactGlb, BadInputThrowsAndLeavesTheOldFile) {
  const auto& model = Model();
  const std::string path = TmpPath("compact_bad.glb");
  ExportCompactGlb(Performance(3, 5), path);
  const auto size_before = std::filesystem::file_size(path);
  CompactGlbWriter w(path, "face", model.rest().positions_mm, model.rest().triangles);
  std::vector<Eigen::Vector3f> short_frame(10);
  EXPECT_THROW(w.AddFrame(0.0, short_frame), Error);
  w.AddFrame(0.0, model.rest().positions_mm);
  EXPECT_THROW(w.AddFrame(0.0, model.rest().positions_mm), Error);  // time does not increase
  auto nan = model.rest().positions_mm;
  nan[5].x() = std::nanf("");
  EXPECT_THROW(w.AddFrame(1.0, nan), Error);
  const Eigen::Quaternionf q = Eigen::Quaternionf::Identity();
  EXPECT_THROW(w.AddFrame(2.0, model.rest().positions_mm, &q), Error);  // head on some frames only
  EXPECT_EQ(std::filesystem::file_size(path), size_before);             // nothing written before Finish
  EXPECT_THROW(CompactGlbWriter(path, "f", {}, {}), Error);
  CompactGlbOptions bad;
  bad.tolerance_mm = 0;
  EXPECT_THROW(CompactGlbWriter(path, "f", model.rest().positions_mm, model.rest().triangles, bad), Error);
  CompactGlbWriter empty(path, "f", model.rest().positions_mm, model.rest().triangles);
  EXPECT_THROW(empty.Finish(), Error);
  EXPECT_THROW(CompactGlbWriter("/nonexistent_dir/x.glb", "f", model.rest().positions_mm, model.rest().triangles),
               Error);
}

}  // namespace
}  // namespace facecap::io

namespace facecap::io {
namespace {

// Frames made again from their source when Finish reads them back (issue 13: nothing on disk) give
// the same file, byte for byte, as frames spilled to the temporary file; on two seeds.
TEST(CompactGlb, RegeneratedFramesGiveTheSameFileWithNothingSpilled) {
  for (unsigned seed : {4u, 5u}) {
    const MeshAnimation a = Performance(60, seed);
    const std::string spilled = TmpPath("compact_spilled.glb"), regen = TmpPath("compact_regen.glb");
    CompactGlbWriter w1(spilled, "face", a.rest_positions_mm, a.triangles);
    CompactGlbWriter w2(regen, "face", a.rest_positions_mm, a.triangles);
    int calls = 0;
    w2.RegenerateFramesWith([&](int f, std::vector<Eigen::Vector3f>* p) {
      ++calls;
      *p = a.frames_mm.at(f);
    });
    EXPECT_FALSE(std::filesystem::exists(regen + ".frames.tmp"));
    for (size_t f = 0; f < a.frames_mm.size(); ++f) {
      w1.AddFrame(a.times_s[f], a.frames_mm[f], &a.head_rotations[f], &a.head_translations_mm[f]);
      w2.AddFrame(a.times_s[f], a.frames_mm[f], &a.head_rotations[f], &a.head_translations_mm[f]);
    }
    const CompactGlbReport r1 = w1.Finish(), r2 = w2.Finish();
    EXPECT_EQ(r1.temp_bytes, 12u * a.rest_positions_mm.size() * a.frames_mm.size());
    EXPECT_EQ(r2.temp_bytes, 0u);
    EXPECT_GE(calls, static_cast<int>(a.frames_mm.size()));
    EXPECT_EQ(r1.components, r2.components);
    EXPECT_EQ(r1.max_error_mm, r2.max_error_mm);
    std::ifstream f1(spilled, std::ios::binary), f2(regen, std::ios::binary);
    const std::string b1((std::istreambuf_iterator<char>(f1)), {}), b2((std::istreambuf_iterator<char>(f2)), {});
    EXPECT_EQ(b1.size(), r1.bytes);
    EXPECT_TRUE(b1 == b2) << "seed " << seed;
  }
}

TEST(CompactGlb, AFrameSourceIsRefusedLateAndCheckedWhenRead) {
  const auto& model = Model();
  const std::string path = TmpPath("compact_source_bad.glb");
  {
    CompactGlbWriter w(path, "face", model.rest().positions_mm, model.rest().triangles);
    w.AddFrame(0.0, model.rest().positions_mm);
    EXPECT_THROW(w.RegenerateFramesWith([](int, std::vector<Eigen::Vector3f>*) {}), Error);  // after a frame
  }
  CompactGlbWriter w(path, "face", model.rest().positions_mm, model.rest().triangles);
  EXPECT_THROW(w.RegenerateFramesWith(nullptr), Error);
  w.RegenerateFramesWith([](int, std::vector<Eigen::Vector3f>* p) { p->assign(3, Eigen::Vector3f::Zero()); });
  std::vector<Eigen::Vector3f> moved = model.rest().positions_mm;
  moved[0].x() += 1.f;
  w.AddFrame(0.0, moved);
  try {
    w.Finish();
    FAIL() << "a source with the wrong vertex count must be refused";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("frame source gave 3 vertices"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(std::filesystem::exists(path));
}

}  // namespace
}  // namespace facecap::io

namespace facecap::io {
namespace {

// Issue 13's goal: one minute of the default face at 30 fps (every DOF on a random walk, the head
// turning) in at most 10 MB, every vertex of every frame within 0.05 mm, as read back. Frames are
// made again from their DOFs (nothing spilled, nothing held): the test costs ~10 s of CPU.
TEST(CompactGlb, OneMinuteOfTheDefaultFaceIsAtMostTenMegabytes) {
  const auto& model = Model();
  const int nd = model.DofCount();
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<double> phase(nd), speed(nd), amp(nd);
  for (int d = 0; d < nd; ++d) {
    phase[d] = 6.3 * u(rng);
    speed[d] = 0.5 + 2.0 * u(rng);
    amp[d] = u(rng) < 0.6 ? u(rng) : 0.0;
  }
  auto frame = [&](int f, std::vector<Eigen::Vector3f>* p) {
    std::vector<double> dofs(nd);
    for (int d = 0; d < nd; ++d)
      dofs[d] = model.DofMin(d) +
                amp[d] * (0.5 + 0.5 * std::sin(speed[d] * f / 30.0 + phase[d])) * (model.DofMax(d) - model.DofMin(d));
    model.DeformGeometric(dofs, p);
  };
  const int frames = 1800;
  const std::string path = TmpPath("compact_minute.glb");
  CompactGlbWriter w(path, "face", model.rest().positions_mm, model.rest().triangles);
  w.RegenerateFramesWith(frame);
  std::vector<Eigen::Vector3f> p;
  for (int f = 0; f < frames; ++f) {
    frame(f, &p);
    const Eigen::Quaternionf q(Eigen::AngleAxisf(0.3f * std::sin(f / 30.f), Eigen::Vector3f::UnitY()));
    const Eigen::Vector3f t(0.2f * f, 0.f, 0.f);
    w.AddFrame(f / 30.0, p, &q, &t);
  }
  const CompactGlbReport r = w.Finish();
  const GlbAnimation g = ReadAnimatedGlb(path);
  double worst = 0;
  for (int f = 0; f < frames; ++f) {
    frame(f, &p);
    worst = std::max(worst, MaxError(g.PositionsAt(f / 30.0), p));
  }
  std::printf("one minute: %d components, %d moving vertices, %.2f MB, worst vertex %.4f mm (writer %.4f), %s\n",
              r.components, r.moving_vertices, r.bytes / 1e6, worst, r.max_error_mm,
              r.quantized ? "quantized" : "float");
  EXPECT_TRUE(r.quantized);
  EXPECT_LE(r.bytes, 10'000'000u);
  EXPECT_LE(worst, 0.05);
  EXPECT_LE(r.max_error_mm, 0.05);
  EXPECT_NEAR(worst, r.max_error_mm, 1e-3);
}

}  // namespace
}  // namespace facecap::io
