// The contrast centroid beside skin under other shading (DetectionOptions::shaded_background): a
// sticker whose rim touches a crease (skin x 0.6) or a lit lip (skin x 1.25) 0-2 px away reads that
// side's rim against the ring's plane as less (lit) or more (dark) marker, and its centroid moves
// off the centre (clean seed 1's mouth_l: 0.25-0.45 px while 94-100 % visible). Read as a mix of the
// marker and the same skin shaded k x, k within what the ring shows, the rim weighs as it should.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <optional>
#include <random>

#include "facecap/core/error.h"
#include "facecap/tracking/colour_predicate.h"
#include "facecap/tracking/marker_detector.h"
#include "synthetic_images.h"

namespace facecap {
namespace {

const cv::Vec3b kBlue(190, 90, 40);

struct Case {
  testing::Disc sticker;
  Eigen::Vector2d n{1, 0};  // from the sticker towards the shaded region
  double gap_px = 0;        // between the sticker's edge and the region
  double band_px = 0;       // the region's width (0: a half-plane)
  double shade = 1;         // the region's skin x shade
  double blur = 0.5, noise = 2;
};

// Seeds alternate a crease (0.6) and a lit lip (1.25); gap 0-2 px, a band of 2-6 px or a half-plane,
// blur 0.3-0.8 px, noise sigma 1-4, radius 3.2-4.2 px, from a random side.
Case RandomCase(uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0, 1);
  Case c;
  c.sticker.centre_px = {20 + u(rng), 20 + u(rng)};
  c.sticker.radius_px = 3.2 + u(rng);
  c.sticker.bgr = kBlue;
  const double side = 2 * M_PI * u(rng);
  c.n = {std::cos(side), std::sin(side)};
  c.gap_px = 2 * u(rng);
  c.band_px = seed % 3 == 0 ? 0.0 : 2 + 4 * u(rng);
  c.shade = seed % 2 ? 0.6 : 1.25;
  c.blur = 0.3 + 0.5 * u(rng);
  c.noise = 1 + 3 * u(rng);
  return c;
}

cv::Mat Render(const Case& c, uint32_t seed, bool shaded_region = true) {
  cv::Mat img = testing::SkinBackground(40, 40, 0.0, seed);
  if (shaded_region) {
    const int ss = 8;
    for (int y = 0; y < img.rows; ++y)
      for (int x = 0; x < img.cols; ++x) {
        int in = 0;
        for (int sy = 0; sy < ss; ++sy)
          for (int sx = 0; sx < ss; ++sx) {
            const Eigen::Vector2d q(x - 0.5 + (sx + 0.5) / ss, y - 0.5 + (sy + 0.5) / ss);
            const double s = (q - c.sticker.centre_px).dot(c.n) - c.sticker.radius_px - c.gap_px;
            in += s >= 0 && (c.band_px <= 0 || s <= c.band_px);
          }
        const double f = 1 + (c.shade - 1) * in / (ss * ss);
        cv::Vec3b& p = img.at<cv::Vec3b>(y, x);
        for (int k = 0; k < 3; ++k) p[k] = cv::saturate_cast<uint8_t>(p[k] * f);
      }
  }
  testing::DrawDisc(&img, c.sticker);
  return testing::BlurredNoisy(img, c.blur, c.noise, seed + 100);
}

const MarkerCandidate* Nearest(const std::vector<MarkerCandidate>& cands, const Eigen::Vector2d& p) {
  const MarkerCandidate* best = nullptr;
  for (const MarkerCandidate& c : cands)
    if ((c.centre_px - p).norm() < 4 && (!best || (c.centre_px - p).norm() < (best->centre_px - p).norm())) best = &c;
  return best;
}

// The sticker nearest `centre_px` as the plain model and the shaded model detect it (nullopt: missed).
struct BothModels {
  std::optional<MarkerCandidate> plain, shaded;
};
BothModels DetectBoth(const cv::Mat& img, const Eigen::Vector2d& centre_px) {
  static const ColourPredicate blue = ColourPredicate::LoadPresetOrFile("blue");  // read once
  DetectionOptions plain_options;
  plain_options.shaded_background = false;
  BothModels out;
  const std::vector<MarkerCandidate> plain = DetectMarkers(img, blue, plain_options), shaded = DetectMarkers(img, blue);
  if (const MarkerCandidate* m = Nearest(plain, centre_px)) out.plain = *m;
  if (const MarkerCandidate* m = Nearest(shaded, centre_px)) out.shaded = *m;
  return out;
}

// 24 seeds: the shaded model's centres are on average under half as far from the truth as the plain
// model's, and never much further on any seed.
TEST(ShadedRim, CentresStickersBesideCreasesAndLitSkin) {
  double plain_sum = 0, shaded_sum = 0;
  int n = 0;
  for (uint32_t seed = 1; seed <= 24; ++seed) {
    const Case c = RandomCase(seed);
    const auto [plain, shaded] = DetectBoth(Render(c, seed), c.sticker.centre_px);
    ASSERT_TRUE(plain) << "seed " << seed;
    ASSERT_TRUE(shaded) << "seed " << seed;
    const double e0 = (plain->centre_px - c.sticker.centre_px).norm();
    const double e1 = (shaded->centre_px - c.sticker.centre_px).norm();
    // The gates and the area keep the plain model's.
    EXPECT_EQ(plain->area_px, shaded->area_px) << "seed " << seed;
    EXPECT_LE(e1, e0 + 0.05) << "seed " << seed;
    std::printf("  seed %2u: %s x%.2f, gap %.2f px, %s, blur %.2f, noise %.1f: %.3f -> %.3f px\n", seed,
                c.shade < 1 ? "crease" : "lit", c.shade, c.gap_px, c.band_px > 0 ? "band" : "half-plane", c.blur,
                c.noise, e0, e1);
    plain_sum += e0, shaded_sum += e1, ++n;
  }
  std::printf("  mean centre error: plain %.3f px, shaded %.3f px\n", plain_sum / n, shaded_sum / n);
  EXPECT_LT(shaded_sum, 0.5 * plain_sum);
  EXPECT_LT(shaded_sum / n, 0.1);
}

// On plain (ramped) skin the ring has no shaded outliers: the centre is the plain model's, bit for bit.
TEST(ShadedRim, LeavesStickersOnPlainSkinAlone) {
  for (uint32_t seed = 1; seed <= 8; ++seed) {
    const Case c = RandomCase(seed);
    const auto [plain, shaded] = DetectBoth(Render(c, seed, false), c.sticker.centre_px);
    ASSERT_TRUE(plain) << "seed " << seed;
    ASSERT_TRUE(shaded) << "seed " << seed;
    EXPECT_EQ(plain->centre_px, shaded->centre_px) << "seed " << seed;
  }
}

// The dark backdrop beyond the silhouette (grey, 18 grey levels off the line k x skin: nearly a dark
// skin) beside a sticker: the centre is no further from the truth than the plain model's.
TEST(ShadedRim, IgnoresABackdropOfAnotherColour) {
  int compared = 0;
  for (uint32_t seed = 1; seed <= 8; ++seed) {
    Case c = RandomCase(seed);
    c.band_px = 0;
    cv::Mat img = testing::SkinBackground(40, 40, 0.0, seed);
    for (int y = 0; y < img.rows; ++y)
      for (int x = 0; x < img.cols; ++x)
        if ((Eigen::Vector2d(x, y) - c.sticker.centre_px).dot(c.n) > c.sticker.radius_px + c.gap_px + 0.5)
          img.at<cv::Vec3b>(y, x) = cv::Vec3b(55, 60, 62);
    testing::DrawDisc(&img, c.sticker);
    img = testing::BlurredNoisy(img, c.blur, c.noise, seed + 100);
    const auto [plain, shaded] = DetectBoth(img, c.sticker.centre_px);
    if (!plain) continue;  // the backdrop's edge may merge with it: nothing to compare
    ASSERT_TRUE(shaded) << "seed " << seed;
    ++compared;
    const double e0 = (plain->centre_px - c.sticker.centre_px).norm();
    const double e1 = (shaded->centre_px - c.sticker.centre_px).norm();
    std::printf("  seed %2u: backdrop %.2f px away: %.3f -> %.3f px\n", seed, c.gap_px, e0, e1);
    EXPECT_LE(e1, e0 + 0.05) << "seed " << seed;
  }
  EXPECT_GE(compared, 6);  // every seed is compared today; a skip on each would prove nothing
}

TEST(ShadedRim, RejectsBadOptions) {
  DetectionOptions o;
  o.min_shade = 0;
  EXPECT_THROW(o.Check(), Error);
  o = DetectionOptions{};
  o.max_shade = 0.9;
  EXPECT_THROW(o.Check(), Error);
  o = DetectionOptions{};
  o.min_shaded_ring_px = 0;
  EXPECT_THROW(o.Check(), Error);
  o = DetectionOptions{};
  o.shade_residual = -1;
  EXPECT_THROW(MarkerDetector{o}, Error);
  EXPECT_NO_THROW(DetectionOptions{}.Check());
}

}  // namespace
}  // namespace facecap
