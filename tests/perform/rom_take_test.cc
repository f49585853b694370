#include "facecap/perform/rom_take.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <random>

#include "facecap/core/error.h"
#include "facecap/face/expressions.h"
#include "facecap/perform/performance_pipeline.h"
#include "perform/default_face_fixture.h"

namespace facecap::perform {
namespace {

using testing::Face;

TEST(RomTake, ParsesFrameRanges) {
  const auto r = ParseFrameRanges("30-45, smile:60-75,90", "--holds");
  ASSERT_EQ(r.size(), 3u);
  EXPECT_EQ(r[0].name, "hold_1");
  EXPECT_EQ(r[0].first, 30);
  EXPECT_EQ(r[0].last, 45);
  EXPECT_EQ(r[1].name, "smile");
  EXPECT_EQ(r[1].ToString(), "smile:60-75");
  EXPECT_EQ(r[2].first, 90);
  EXPECT_EQ(r[2].last, 90);
  for (const char* bad : {"", ",", "a-b", "45-30", ":3-4", "-5", "3-", "1.5-4", "x:"}) {
    try {
      ParseFrameRanges(bad, "--holds");
      ADD_FAILURE() << "accepted '" << bad << "'";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("--holds"), std::string::npos) << e.what();
    }
  }
}

// A range-of-motion take of an "actor" (the default face with its muscles a few mm off the
// default rig): neutral, then each expression eased in over 8 frames, held 16, eased out over 8
// and 6 frames of neutral; markers in a head frame turned and shifted from the mesh frame, with
// tracking noise. `hold_truth` gets the frames each expression is fully held.
struct RomTake {
  MarkerFrames frames;
  std::vector<int64_t> numbers;
  std::vector<Eigen::Vector3d> neutral;  // exact, head frame
  std::vector<FrameRange> hold_truth;
  face::MuscleRig actor;
};

RomTake MakeRomTake(unsigned seed, double noise_mm, bool with_holds = true) {
  const auto& f = Face();
  const auto expressions =
      face::LoadExpressions(std::string(FACECAP_SOURCE_DIR) + "/assets/expressions/universal.json");
  RomTake t;
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(-3.f, 3.f);
  std::normal_distribution<double> noise(0.0, noise_mm);
  t.actor = f.model->rig();
  for (auto& m : t.actor.muscles)
    if (m.type == face::MuscleType::kLinear) {
      m.insertion_mm += Eigen::Vector3f(u(rng), u(rng), 0.3f * u(rng));
      m.bone_mm += Eigen::Vector3f(u(rng), u(rng), 0.3f * u(rng));
    }
  const face::FaceModel actor(f.model->rest(), t.actor);
  const Eigen::Isometry3d head_from_mesh =
      Eigen::Translation3d(3, -40, -80) * Eigen::AngleAxisd(0.1, Eigen::Vector3d(1, 0.4, 0).normalized());
  for (int v : f.marker_vertices) t.neutral.push_back(head_from_mesh * f.model->rest().positions_mm[v].cast<double>());
  auto add = [&](const std::vector<double>& dofs) {
    std::vector<Eigen::Vector3f> p;
    actor.DeformVertices(dofs, f.marker_vertices, &p);
    std::vector<std::optional<Eigen::Vector3d>> row;
    for (const auto& q : p)
      row.push_back(head_from_mesh * q.cast<double>() + Eigen::Vector3d(noise(rng), noise(rng), noise(rng)));
    t.numbers.push_back(static_cast<int64_t>(t.frames.size()));
    t.frames.push_back(row);
  };
  for (int i = 0; i < 10; ++i) add(actor.RestDofs());
  for (size_t e = 0; e < (with_holds ? expressions.size() : 0); ++e) {
    // Expressions that move no marker clearly (disgust at 0.8: ~1 mm, at the detector's 1 mm
    // neutral band) are left out of the take: whether they read as a hold is a coin toss.
    std::vector<Eigen::Vector3f> held;
    actor.DeformVertices(face::ExpressionDofs(t.actor, expressions[e], 0.8), f.marker_vertices, &held);
    double move = 0;
    for (size_t j = 0; j < held.size(); ++j)
      move = std::max(move, static_cast<double>((held[j] - f.model->rest().positions_mm[f.marker_vertices[j]]).norm()));
    if (move < 1.6) continue;
    const int first_held = static_cast<int>(t.frames.size()) + 8;
    for (int i = 0; i < 32; ++i) {
      const double w = i < 8    ? 0.5 - 0.5 * std::cos(M_PI * i / 8)
                       : i < 24 ? 1.0
                                : 0.5 + 0.5 * std::cos(M_PI * (i - 24) / 8);
      add(face::ExpressionDofs(t.actor, expressions[e], 0.8 * w));
    }
    t.hold_truth.push_back({expressions[e].name, first_held, first_held + 15});
    for (int i = 0; i < 6; ++i) add(actor.RestDofs());
  }
  return t;
}

TEST(RomTake, FindsTheHeldExpressions) {
  for (unsigned seed : {1u, 2u, 3u}) {
    const RomTake t = MakeRomTake(seed, 0.1);
    const std::vector<FrameRange> holds = DetectHolds(t.frames, t.numbers, t.neutral);
    ASSERT_EQ(holds.size(), t.hold_truth.size()) << "seed " << seed;
    for (size_t h = 0; h < holds.size(); ++h) {
      EXPECT_EQ(holds[h].name, "hold_" + std::to_string(h + 1));
      // Within the true hold and most of it; up to 3 frames of the ease either side, where a small
      // expression still moves less than 0.1 mm a frame.
      EXPECT_GE(holds[h].first, t.hold_truth[h].first - 3) << t.hold_truth[h].name;
      EXPECT_LE(holds[h].last, t.hold_truth[h].last + 3) << t.hold_truth[h].name;
      EXPECT_GE(holds[h].last - holds[h].first + 1, 10) << t.hold_truth[h].name;
    }
  }
  // A take that never leaves the neutral holds nothing.
  const RomTake still = MakeRomTake(4, 0.1, false);
  EXPECT_TRUE(DetectHolds(still.frames, still.numbers, still.neutral).empty());
}

TEST(RomTake, MeanPoseAveragesSeenFramesOnly) {
  MarkerFrames frames(4, std::vector<std::optional<Eigen::Vector3d>>(2));
  const std::vector<int64_t> numbers = {10, 11, 12, 13};
  for (int f = 0; f < 4; ++f) frames[f][0] = Eigen::Vector3d(f, 0, 0);
  frames[2][1] = Eigen::Vector3d(1, 1, 1);  // seen in 1 of 4 frames
  const auto pose = MeanPose(frames, numbers, {"", 11, 13});
  EXPECT_NEAR((pose[0] - Eigen::Vector3d(2, 0, 0)).norm(), 0.0, 1e-12);
  EXPECT_FALSE(pose[1].allFinite());  // under half the range's frames
  EXPECT_TRUE(MeanPose(frames, numbers, {"", 12, 12})[1].allFinite());
  EXPECT_THROW(MeanPose(frames, numbers, {"late", 20, 30}), Error);
  EXPECT_THROW(MeanPose(frames, {1, 2}, {"", 1, 2}), Error);
  EXPECT_THROW(DetectHolds(frames, numbers, {Eigen::Vector3d::Zero()}), Error);  // 2 markers, 1 neutral
  HoldDetectionOptions bad;
  bad.min_frames = 0;
  EXPECT_THROW(DetectHolds(frames, numbers, {Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()}, bad), Error);
}

TEST(RomTake, FitFromTheTrackedTakeMovesTheRigTowardsTheActor) {
  const auto& f = Face();
  for (unsigned seed : {5u, 6u}) {
    const RomTake t = MakeRomTake(seed, 0.05);
    Correspondences corr(f.marker_names);
    for (size_t i = 0; i < f.marker_vertices.size(); ++i) corr.Set(static_cast<int>(i), f.marker_vertices[i]);
    const Rbf3d rbf = FitMarkerToMeshRbf(t.neutral, corr, f.model->rest().positions_mm);
    RomDescription rom;
    rom.neutral = FrameRange{"", 0, 9};
    const RomFit fit =
        FitRigToRomTake(*f.model, corr, rbf, f.marker_names, t.frames, t.numbers, t.neutral, rom, ActorFitOptions{});
    std::printf("seed %u: %zu holds, IK residual %.3f -> %.3f mm, %d muscles fitted\n", seed, fit.holds.size(),
                fit.summary.initial_rms_mm, fit.summary.final_rms_mm, fit.summary.muscles_fitted);
    EXPECT_EQ(fit.holds.size(), t.hold_truth.size());
    EXPECT_EQ(fit.markers.size(), f.marker_names.size());
    EXPECT_LT(fit.summary.final_rms_mm, 0.8 * fit.summary.initial_rms_mm);
    // The fitted insertions moved towards the actor's (mean distance over the fitted linear muscles).
    double before = 0, after = 0;
    int n = 0;
    for (size_t k = 0; k < fit.rig.muscles.size(); ++k) {
      if (fit.rig.muscles[k].type != face::MuscleType::kLinear ||
          fit.rig.muscles[k].insertion_mm == f.model->rig().muscles[k].insertion_mm)
        continue;
      before += (f.model->rig().muscles[k].insertion_mm - t.actor.muscles[k].insertion_mm).norm();
      after += (fit.rig.muscles[k].insertion_mm - t.actor.muscles[k].insertion_mm).norm();
      ++n;
    }
    ASSERT_GT(n, 0);
    std::printf("  insertions of %d fitted muscles: %.2f -> %.2f mm from the actor's (mean)\n", n, before / n,
                after / n);
    const nlohmann::json record = fit.ToJson("rom.csv");
    EXPECT_EQ(record["take"], "rom.csv");
    EXPECT_EQ(record["neutral"], "neutral:0-9");
    EXPECT_EQ(record["holds"].size(), t.hold_truth.size());
  }
}

TEST(RomTake, FitRefusesWhatItCannotUse) {
  const auto& f = Face();
  const RomTake t = MakeRomTake(7, 0.05);
  Correspondences corr(f.marker_names);
  for (size_t i = 0; i < f.marker_vertices.size(); ++i) corr.Set(static_cast<int>(i), f.marker_vertices[i]);
  const Rbf3d rbf = FitMarkerToMeshRbf(t.neutral, corr, f.model->rest().positions_mm);
  RomDescription rom;
  EXPECT_THROW(FitRigToRomTake(*f.model, corr, Rbf3d{}, f.marker_names, t.frames, t.numbers, t.neutral, rom), Error);
  EXPECT_THROW(FitRigToRomTake(*f.model, corr, rbf, f.marker_names, t.frames, t.numbers, {t.neutral[0]}, rom), Error);
  // Only the neutral: no hold to fit to.
  const RomTake still = MakeRomTake(7, 0.05, false);
  EXPECT_THROW(FitRigToRomTake(*f.model, corr, rbf, f.marker_names, still.frames, still.numbers, t.neutral, rom),
               Error);
  // Names the correspondences do not know: no marker takes part.
  std::vector<std::string> other(f.marker_names.size(), "x");
  for (size_t i = 0; i < other.size(); ++i) other[i] += std::to_string(i);
  EXPECT_THROW(FitRigToRomTake(*f.model, corr, rbf, other, t.frames, t.numbers, t.neutral, rom), Error);
}

}  // namespace
}  // namespace facecap::perform
