// Light adaptation of the colour predicate (issue 11): the light estimated from confident
// markers' colours (von Kries), the predicate re-baked under it, bounds that keep it off skin.
#include "facecap/tracking/colour_adaptation.h"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <random>

#include "facecap/core/error.h"
#include "facecap/tracking/colour_predicate.h"
#include "facecap/tracking/colour_presets.h"

namespace facecap {
namespace {

// Samples of `markers` stickers (blue) on skin under light `gain`, each with its own shading
// (`shade` per marker, changing as the head turns) and a little noise.
std::vector<ColourSample> Samples(int markers, const Eigen::Vector3d& gain, double shade_change, std::mt19937* rng) {
  std::normal_distribution<float> noise(0, 1.0f);
  std::vector<ColourSample> out;
  for (int i = 0; i < markers; ++i)
    for (int view = 0; view < 2; ++view) {
      const float shade = static_cast<float>(0.7 + 0.05 * i + shade_change * (i % 3 - 1));
      const Eigen::Vector3f g = gain.cast<float>() * shade;
      ColourSample s;
      s.marker = i;
      s.view = view;
      s.marker_bgr =
          Eigen::Vector3f(200, 95, 45).cwiseProduct(g) + Eigen::Vector3f(noise(*rng), noise(*rng), noise(*rng));
      s.background_bgr =
          Eigen::Vector3f(120, 150, 205).cwiseProduct(g) + Eigen::Vector3f(noise(*rng), noise(*rng), noise(*rng));
      out.push_back(s);
    }
  return out;
}

TEST(ColourAdaptation, FollowsBrightnessAndCastDespiteShading) {
  for (uint32_t seed : {1u, 2u, 3u}) {
    std::mt19937 rng(seed);
    ColourAdaptation a(12);
    for (int f = 0; f < 5; ++f) EXPECT_FALSE(a.Update(Samples(12, {1, 1, 1}, 0, &rng)));  // references
    EXPECT_NEAR(a.light_gain_bgr()[0], 1, 1e-9);
    // Light 40 % darker with a cast (more red, less blue); shading changes by up to 10 % per marker.
    const Eigen::Vector3d light(0.6 * 0.92, 0.6, 0.6 * 1.08);
    int rebakes = 0;
    for (int f = 0; f < 20; ++f) {
      if (a.Update(Samples(12, light, 0.1 * std::sin(f), &rng))) a.MarkBaked(), ++rebakes;
    }
    EXPECT_GE(rebakes, 1);
    // Chromaticity (the gain's shares) exactly, brightness within the shading's spread.
    const Eigen::Vector3d g = a.light_gain_bgr();
    EXPECT_NEAR(g[0] / g[1], 0.92, 0.01) << seed;
    EXPECT_NEAR(g[2] / g[1], 1.08, 0.01) << seed;
    EXPECT_NEAR(g[1], 0.6, 0.06) << seed;
    EXPECT_EQ(a.samples_used(), 24);
  }
}

TEST(ColourAdaptation, TooFewMarkersOrBadSamplesKeepTheLight) {
  std::mt19937 rng(4);
  ColourAdaptation a(12);
  for (int f = 0; f < 5; ++f) a.Update(Samples(12, {1, 1, 1}, 0, &rng));
  // Three markers (under min_markers = 4): no evidence, the light stays.
  for (int f = 0; f < 10; ++f) EXPECT_FALSE(a.Update(Samples(3, {0.5, 0.5, 0.5}, 0, &rng)));
  EXPECT_NEAR(a.light_gain_bgr()[1], 1, 1e-9);
  EXPECT_EQ(a.samples_used(), 0);
  // Clipped or black colours, unknown markers and views are ignored.
  std::vector<ColourSample> bad = Samples(12, {1, 1, 1}, 0, &rng);
  for (ColourSample& s : bad) s.marker_bgr = Eigen::Vector3f(255, 255, 255);
  bad.push_back({40, 0, {100, 100, 100}, {100, 100, 100}});
  bad.push_back({0, 7, {100, 100, 100}, {100, 100, 100}});
  EXPECT_FALSE(a.Update(bad));
  EXPECT_NEAR(a.light_gain_bgr()[1], 1, 1e-9);
  // Empty input.
  EXPECT_FALSE(a.Update({}));
}

TEST(ColourAdaptation, BoundedSoItCannotTurnSkinIntoStickers) {
  // Every "marker" suddenly reads as its skin (a hand over all of them, say): the chromaticity
  // correction is bounded, and the blue predicate under the adapted light still rejects skin.
  std::mt19937 rng(5);
  ColourAdaptation a(12);
  for (int f = 0; f < 5; ++f) a.Update(Samples(12, {1, 1, 1}, 0, &rng));
  for (int f = 0; f < 40; ++f) {
    std::vector<ColourSample> s = Samples(12, {1, 1, 1}, 0, &rng);
    for (ColourSample& c : s) c.marker_bgr = c.background_bgr = Eigen::Vector3f(60, 110, 230);  // far redder
    a.Update(s);
    a.MarkBaked();
  }
  const Eigen::Vector3d g = a.light_gain_bgr();
  // Each channel within +-max_chroma of the brightness: the channels' spread is bounded.
  const double c = a.options().max_chroma;
  EXPECT_LE(g.maxCoeff() / g.minCoeff(), (1 + c) / (1 - c) * 1.001);
  const ColourPredicate blue = ColourPredicate::LoadPresetOrFile("blue").UnderLight(cv::Vec3d(g[0], g[1], g[2]));
  const auto skin = SyntheticBackgroundSamples(6000, 11);
  EXPECT_LT(blue.Evaluate({cv::Vec3b(200, 95, 45)}, skin).false_positive_rate, 0.03);
}

TEST(ColourAdaptation, DisabledAndBadOptions) {
  ColourAdaptationOptions off;
  off.enabled = false;
  std::mt19937 rng(6);
  ColourAdaptation a(12, off);
  for (int f = 0; f < 10; ++f) EXPECT_FALSE(a.Update(Samples(12, {0.5, 0.5, 0.5}, 0, &rng)));
  EXPECT_NEAR(a.light_gain_bgr()[0], 1, 1e-12);
  ColourAdaptationOptions bad;
  bad.smoothing = 0;
  EXPECT_THROW(ColourAdaptation(12, bad), Error);
  EXPECT_THROW(ColourAdaptation(-1), Error);
  bad = {};
  bad.max_chroma = 0.7;
  EXPECT_THROW(bad.Check(), Error);
  EXPECT_THROW(ColourAdaptationOptions::FromJson(nlohmann::json{{"max_brightness", 0.5}}, "setup.json"), Error);
  EXPECT_THROW(ColourAdaptationOptions::FromJson(nlohmann::json{{"enabled", "yes"}}, "setup.json"), Error);
  const ColourAdaptationOptions back = ColourAdaptationOptions::FromJson(ColourAdaptationOptions{}.ToJson(), "x");
  EXPECT_EQ(back.reference_frames, ColourAdaptationOptions{}.reference_frames);
}

TEST(ColourPredicateUnderLight, FollowsTheLightAndKeepsTheTrainedOne) {
  const ColourPredicate blue = ColourPredicate::LoadPresetOrFile("blue");
  // Under gain 1 the table is the trained one, bit for bit.
  const ColourPredicate same = blue.UnderLight(cv::Vec3d(1, 1, 1));
  for (int i = 0; i < (1 << 15); ++i) ASSERT_EQ(same.Lut()[i], blue.Lut()[i]) << i;
  // A sticker and skin under a strong cast (far beyond the preset's +-8 % tint) and half the light.
  const cv::Vec3d light(0.5 * 0.7, 0.5, 0.5 * 1.3);
  auto lit = [&](cv::Vec3b c) {
    return cv::Vec3b(cv::saturate_cast<uint8_t>(c[0] * light[0]), cv::saturate_cast<uint8_t>(c[1] * light[1]),
                     cv::saturate_cast<uint8_t>(c[2] * light[2]));
  };
  const auto stickers = SyntheticStickerSamples(StickerColour::kBlue, 3000, 21);
  const auto skin = SyntheticBackgroundSamples(6000, 22);
  std::vector<cv::Vec3b> stickers_lit, skin_lit;
  for (auto c : stickers) stickers_lit.push_back(lit(c));
  for (auto c : skin) skin_lit.push_back(lit(c));
  const ColourSeparability before = blue.Evaluate(stickers_lit, skin_lit);
  const ColourPredicate adapted = blue.UnderLight(light);
  const ColourSeparability after = adapted.Evaluate(stickers_lit, skin_lit);
  const ColourSeparability trained = blue.Evaluate(stickers, skin);
  EXPECT_GT(after.recall, trained.recall - 0.03);
  EXPECT_GT(after.recall, before.recall + 0.05);
  EXPECT_LT(after.false_positive_rate, 0.01);
  EXPECT_EQ(adapted.light_gain_bgr(), light);
  EXPECT_THROW(blue.UnderLight(cv::Vec3d(0, 1, 1)), Error);
  EXPECT_THROW(blue.UnderLight(cv::Vec3d(1, 1, 100)), Error);
  // An untrained predicate stays untrained.
  EXPECT_FALSE(ColourPredicate().UnderLight(cv::Vec3d(0.5, 0.5, 0.5)).IsTrained());
}

}  // namespace
}  // namespace facecap
