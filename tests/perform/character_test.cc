// Driving a character's own blendshapes (perform/character.h): a character baked from the default
// face under ARKit names; the solver recovers known weights from marker targets on several seeds,
// stays within [0, 1], is smooth in time, falls back to the ARKit prior by name where the markers
// see nothing; bad characters and sizes throw.
#include "facecap/perform/character.h"

#include <gtest/gtest.h>

#include <random>

#include "default_face_fixture.h"
#include "facecap/core/error.h"

namespace facecap::perform {
namespace {

using testing::Face;

const Character& Baked() {
  static const Character c = BakeArkitCharacter(*Face().model);
  return c;
}

std::vector<Eigen::Vector3d> MarkerTargets(const Character& c, const std::vector<double>& w, double noise_mm,
                                           unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> n(0, noise_mm);
  const auto p = c.PositionsFor(w);
  std::vector<Eigen::Vector3d> t;
  for (int v : Face().marker_vertices) t.push_back(p[v].cast<double>() + Eigen::Vector3d(n(rng), n(rng), n(rng)));
  return t;
}

int TargetIndex(const Character& c, const std::string& name) {
  const auto it = std::find(c.target_names.begin(), c.target_names.end(), name);
  return it == c.target_names.end() ? -1 : static_cast<int>(it - c.target_names.begin());
}

TEST(Character, BakedFromTheMuscleFaceUnderArkitNames) {
  const Character& c = Baked();
  EXPECT_GE(c.target_names.size(), 20u);
  for (const auto& n : c.target_names) EXPECT_TRUE(ArkitChannelIndex(n)) << n;
  ASSERT_GE(TargetIndex(c, "jawOpen"), 0);
  ASSERT_GE(TargetIndex(c, "mouthSmileLeft"), 0);
  double moved = 0;
  for (const auto& d : c.target_offsets_mm[TargetIndex(c, "mouthSmileLeft")]) moved = std::max(moved, double(d.norm()));
  EXPECT_GT(moved, 3.0);
}

TEST(Character, SolverRecoversKnownWeightsOfDistinctShapes) {
  // Five shapes the 12 markers tell apart: the weights come back.
  Character c;
  c.neutral = Baked().neutral;
  for (const char* name : {"jawOpen", "mouthSmileLeft", "mouthSmileRight", "browOuterUpLeft", "browDownRight"}) {
    c.target_names.push_back(name);
    c.target_offsets_mm.push_back(Baked().target_offsets_mm[TargetIndex(Baked(), name)]);
  }
  BlendshapeSolveOptions o;
  o.regularisation_mm2 = 1e-3;
  o.smoothness_mm2 = 0;
  for (unsigned seed = 1; seed <= 4; ++seed) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> u(0, 1);
    std::vector<double> truth(c.target_names.size());
    for (double& w : truth) w = u(rng);
    BlendshapeSolver solver(c, Face().marker_vertices, o);
    const auto s = solver.Solve(MarkerTargets(c, truth, 0.02, seed));
    EXPECT_TRUE(s.converged);
    EXPECT_EQ(s.markers_used, 12);
    EXPECT_LT(s.rms_residual_mm, 0.1);
    for (size_t k = 0; k < truth.size(); ++k)
      EXPECT_NEAR(s.weights[k], truth[k], 0.05) << c.target_names[k] << " seed " << seed;
  }
}

TEST(Character, SolverFitsTheMarkersOfTheFullArkitCharacter) {
  const Character& c = Baked();
  for (unsigned seed = 1; seed <= 4; ++seed) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> u(0, 1);
    std::vector<double> truth(c.target_names.size(), 0.0);
    for (double& w : truth) w = u(rng) < 0.3 ? u(rng) : 0.0;
    BlendshapeSolver solver(c, Face().marker_vertices);
    const auto s = solver.Solve(MarkerTargets(c, truth, 0.02, seed));
    EXPECT_LT(s.rms_residual_mm, 0.3) << "seed " << seed;
    for (double w : s.weights) EXPECT_TRUE(w >= 0 && w <= 1);
    // The whole face follows the truth closely, though 12 markers cannot tell every shape apart.
    const auto got = c.PositionsFor(s.weights), want = c.PositionsFor(truth);
    double sum = 0;
    for (size_t i = 0; i < got.size(); ++i) sum += (got[i] - want[i]).squaredNorm();
    const double rms = std::sqrt(sum / got.size());
    std::printf("seed %u: marker RMS %.3f mm, whole-mesh RMS vs truth %.3f mm, %d sweeps\n", seed, s.rms_residual_mm,
                rms, s.sweeps);
    EXPECT_LT(rms, 0.5);
  }
}

TEST(Character, BoundedSmoothAndPriorByName) {
  const Character& c = Baked();
  const int jaw = TargetIndex(c, "jawOpen");
  std::vector<double> big(c.target_names.size(), 0.0);
  big[jaw] = 2.5;  // asks for more than the shape can give
  BlendshapeSolver solver(c, Face().marker_vertices);
  auto s = solver.Solve(MarkerTargets(c, big, 0.0, 1));
  EXPECT_NEAR(s.weights[jaw], 1.0, 1e-9);
  for (double w : s.weights) EXPECT_TRUE(w >= 0 && w <= 1);
  // Smoothness: a strong pull toward the previous frame slows a jump.
  BlendshapeSolveOptions sticky;
  sticky.smoothness_mm2 = 1e4;
  BlendshapeSolver slow(c, Face().marker_vertices, sticky);
  std::vector<double> zero(c.target_names.size(), 0.0), open = zero;
  open[jaw] = 0.8;
  slow.Solve(MarkerTargets(c, zero, 0.0, 2));
  const double after_jump = slow.Solve(MarkerTargets(c, open, 0.0, 3)).weights[jaw];
  EXPECT_GT(after_jump, 0.0);
  EXPECT_LT(after_jump, 0.7);
  // No marker seen: the weights are the ARKit channels of the same names (first frame).
  ArkitValues prior;
  prior.fill(0.0);
  prior[*ArkitChannelIndex("mouthSmileLeft")] = 0.6;
  BlendshapeSolver blind(c, Face().marker_vertices);
  const std::vector<Eigen::Vector3d> unseen(12, Eigen::Vector3d::Constant(std::nan("")));
  s = blind.Solve(unseen, &prior);
  EXPECT_EQ(s.markers_used, 0);
  EXPECT_NEAR(s.weights[TargetIndex(c, "mouthSmileLeft")], 0.6, 1e-6);
  EXPECT_NEAR(s.weights[jaw], 0.0, 1e-9);
  EXPECT_EQ(blind.arkit_index()[TargetIndex(c, "mouthSmileLeft")], *ArkitChannelIndex("mouthSmileLeft"));
}

TEST(Character, BadCharactersAndInputThrow) {
  Character none;
  none.neutral = Baked().neutral;
  EXPECT_THROW(none.Check("x"), Error);
  Character dup = Baked();
  dup.target_names[1] = dup.target_names[0];
  try {
    dup.Check("char.glb");
    ADD_FAILURE();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("two morph targets are named"), std::string::npos) << e.what();
  }
  Character empty = Baked();
  empty.target_names[2] = "";
  EXPECT_THROW(empty.Check("x"), Error);
  Character wrong = Baked();
  wrong.target_offsets_mm[0].pop_back();
  EXPECT_THROW(wrong.Check("x"), Error);
  EXPECT_THROW(BlendshapeSolver(none, Face().marker_vertices), Error);
  EXPECT_THROW(BlendshapeSolver(Baked(), {static_cast<int>(Baked().neutral.positions_mm.size())}), Error);
  BlendshapeSolveOptions bad;
  bad.regularisation_mm2 = 0;
  bad.smoothness_mm2 = 0;
  EXPECT_THROW(BlendshapeSolver(Baked(), Face().marker_vertices, bad), Error);
  BlendshapeSolver solver(Baked(), Face().marker_vertices);
  EXPECT_THROW(solver.Solve(std::vector<Eigen::Vector3d>(3)), Error);
}

}  // namespace
}  // namespace facecap::perform
