// Faint stickers found by their colour contrast at the predicted pixel (issue 11): edge-on,
// blurred and noisy, where the colour predicate sees no pixel.
#include "facecap/tracking/faint_marker.h"

#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

#include "facecap/core/assets.h"
#include "facecap/core/error.h"
#include "facecap/tracking/colour_predicate.h"
#include "facecap/tracking/hard_takes.h"
#include "facecap/tracking/marker_detector.h"
#include "synthetic_images.h"

namespace facecap {
namespace {

using testing::Disc;

const cv::Vec3b kBlue(190, 90, 40);

TEST(FaintMarker, FindsEdgeOnStickersThePredicateMisses) {
  const ColourPredicate blue = ColourPredicate::LoadPresetOrFile("blue");
  int found = 0, predicate_found = 0, trials = 0;
  double worst = 0;
  for (uint32_t seed = 1; seed <= 12; ++seed) {
    cv::Mat img = testing::SkinBackground(80, 80, 0, seed);
    const Eigen::Vector2d centre(40.3 + 0.07 * seed, 39.6 - 0.05 * seed);
    // A 7 mm disc at ~79-84 deg: 0.4-0.8 px wide, 8 px tall.
    DrawDisc(&img, Disc{centre, 4.0, kBlue, 0.10 + 0.03 * (seed % 4)});
    img = testing::BlurredNoisy(img, 0.6, 4.0, seed);
    ++trials;
    const std::vector<MarkerCandidate> seen = DetectMarkers(img, blue);
    predicate_found += !seen.empty();
    const auto m = FindFaintMarker(img, centre + Eigen::Vector2d(0.8, -0.9), Eigen::Vector3f(190, 90, 40));
    if (!m) continue;
    ++found;
    EXPECT_TRUE(m->faint);
    worst = std::max(worst, (m->centre_px - centre).norm());
  }
  std::printf("faint markers: %d of %d found (the predicate: %d), worst centroid error %.3f px\n", found, trials,
              predicate_found, worst);
  EXPECT_GE(found, trials - 1);
  EXPECT_LT(predicate_found, trials / 2);  // the case it exists for
  EXPECT_LT(worst, 0.4);
}

TEST(FaintMarker, IgnoresSkinShadingCreasesAndEmptyWindows) {
  for (uint32_t seed = 1; seed <= 6; ++seed) {
    // Bare skin.
    cv::Mat img = testing::BlurredNoisy(testing::SkinBackground(80, 80, 0, seed), 0.6, 4.0, seed);
    EXPECT_FALSE(FindFaintMarker(img, {40, 40}, Eigen::Vector3f(190, 90, 40))) << seed;
    // A dark crease (skin 35 % darker, a line 1.5 px wide through the prediction).
    cv::Mat crease = testing::SkinBackground(80, 80, 0, seed);
    cv::line(crease, {30, 36 + static_cast<int>(seed)}, {50, 44}, cv::Scalar(78, 98, 133), 2, cv::LINE_AA);
    crease = testing::BlurredNoisy(crease, 0.6, 4.0, seed);
    EXPECT_FALSE(FindFaintMarker(crease, {40, 40}, Eigen::Vector3f(190, 90, 40))) << seed;
    // A long blue edge through the window (a sleeve, a lip's edge): reaches the window's border.
    cv::Mat edge = testing::SkinBackground(80, 80, 0, seed);
    cv::line(edge, {40, 10}, {40, 70}, cv::Scalar(190, 90, 40), 1, cv::LINE_AA);
    edge = testing::BlurredNoisy(edge, 0.6, 4.0, seed);
    EXPECT_FALSE(FindFaintMarker(edge, {40, 40}, Eigen::Vector3f(190, 90, 40))) << seed;
  }
}

// Session 6: the shaded side of a turned face. A sticker 2-4 px inside the face's silhouette (the
// backdrop beyond it), the skin darkening across the window, the light at 0.4, noise sigma 5: the
// plane background and the half-peak component keep it and its centroid. (A synthetic guard of
// accuracy; the hard take's own frames, below, are where the session-5 search failed.)
cv::Mat DarkSideOfTheFace(double silhouette_x) {
  cv::Mat img(80, 80, CV_8UC3);
  for (int y = 0; y < 80; ++y)
    for (int x = 0; x < 80; ++x) {
      const double shade = 0.5 - 0.002 * x;  // skin darkening towards the silhouette
      const bool skin = x < silhouette_x;
      img.at<cv::Vec3b>(y, x) =
          skin ? cv::Vec3b(cv::saturate_cast<uchar>(110 * shade), cv::saturate_cast<uchar>(145 * shade),
                           cv::saturate_cast<uchar>(205 * shade))
               : cv::Vec3b(55, 60, 62);  // the synthetic subject's backdrop
    }
  return img;
}

TEST(FaintMarker, FindsStickersBesideTheSilhouetteOnTheDarkSide) {
  int found = 0, trials = 0;
  double worst = 0;
  const cv::Vec3b dark_blue(76, 36, 16);  // kBlue under 0.4 of the light
  for (uint32_t seed = 1; seed <= 8; ++seed) {
    cv::Mat img = DarkSideOfTheFace(43.0 + 0.2 * seed);
    const Eigen::Vector2d centre(40.2 + 0.05 * seed, 40.1 - 0.04 * seed);
    DrawDisc(&img, Disc{centre, 3.0, dark_blue, 0.3});  // turned ~73 deg: 2 px wide, 6 px tall
    img = testing::BlurredNoisy(img, 0.6, 5.0, seed);
    ++trials;
    const auto m = FindFaintMarker(img, centre + Eigen::Vector2d(0.6, -0.8), Eigen::Vector3f(76, 36, 16));
    if (!m) continue;
    ++found;
    worst = std::max(worst, (m->centre_px - centre).norm());
  }
  std::printf("beside the silhouette: %d of %d found, worst centroid error %.3f px\n", found, trials, worst);
  EXPECT_GE(found, trials - 1);
  EXPECT_LT(worst, 0.5);
}

// The same on the hard takes' own frames (fast seed 4, left view: stickers on the dark side next to
// the silhouette, which the session-5 search missed because its component reached the window's
// border): the colour is the one the other view's whole blob shows, as the tracker's is.
TEST(FaintMarker, FindsTheFastTakesStickersOnTheDarkSide) {
  const ColourPredicate blue = ColourPredicate::LoadPresetOrFile("blue");
  const HardTake take = MakeHardTake(HardTakeKind::kFastLightNoiseHand, 4, 64);
  const std::pair<int, int> cases[] = {{8, 6}, {10, 4}, {13, 4}, {63, 4}};  // frame, marker (cheek_l, brow_l)
  int found = 0;
  for (const auto& [frame, marker] : cases) {
    const SyntheticFrame f = take.subject->Render(frame);
    const MarkerTruth& t = f.truth.markers[marker];
    Eigen::Vector3f colour = Eigen::Vector3f::Zero();
    double nearest = 1e9;
    for (const MarkerCandidate& c : DetectMarkers(f.frame.right, blue))
      if ((c.centre_px - t.right.pixel).norm() < nearest)
        nearest = (c.centre_px - t.right.pixel).norm(), colour = c.marker_bgr;
    ASSERT_LT(nearest, 1.0) << "frame " << frame << ": the right view sees " << t.name;
    EXPECT_TRUE(DetectMarkers(f.frame.left(cv::Rect(static_cast<int>(t.left.pixel.x()) - 10,
                                                    static_cast<int>(t.left.pixel.y()) - 10, 21, 21)),
                              blue)
                    .empty())
        << "the predicate sees it: not the case this test is for";
    const auto m = FindFaintMarker(f.frame.left, t.left.pixel + Eigen::Vector2d(0.7, -0.6), colour);
    if (!m) continue;
    ++found;
    EXPECT_LT((m->centre_px - t.left.pixel).norm(), 1.0) << "frame " << frame << " " << t.name;
  }
  EXPECT_GE(found, 3);
}

// Noise alone in a dim, low-contrast window (the contrast just above min_contrast): a peak that
// noise of the border's scatter could make (4 sigma) is no sticker.
TEST(FaintMarker, IgnoresNoiseInDimLowContrastWindows) {
  for (uint32_t seed = 1; seed <= 8; ++seed) {
    cv::Mat img(80, 80, CV_8UC3, cv::Scalar(40, 50, 62));
    img = testing::BlurredNoisy(img, 0.6, 5.0, seed);
    EXPECT_FALSE(FindFaintMarker(img, {40, 40}, Eigen::Vector3f(60, 30, 30))) << seed;
  }
}

TEST(FaintMarker, DegenerateAndBadInput) {
  cv::Mat img = testing::SkinBackground(80, 80, 2, 1);
  DrawDisc(&img, Disc{{40, 40}, 3.0, kBlue, 0.2});
  EXPECT_TRUE(FindFaintMarker(img, {40, 40}, Eigen::Vector3f(190, 90, 40)));
  // Window leaving the image, a colour like the skin (no contrast), a prediction far from it.
  EXPECT_FALSE(FindFaintMarker(img, {3, 40}, Eigen::Vector3f(190, 90, 40)));
  EXPECT_FALSE(FindFaintMarker(img, {40, 40}, Eigen::Vector3f(125, 155, 210)));
  EXPECT_FALSE(FindFaintMarker(img, {45, 40}, Eigen::Vector3f(190, 90, 40)));
  EXPECT_FALSE(FindFaintMarker(img, {NAN, 40}, Eigen::Vector3f(190, 90, 40)));
  EXPECT_THROW(FindFaintMarker(cv::Mat(), {40, 40}, Eigen::Vector3f(190, 90, 40)), Error);
  EXPECT_THROW(FindFaintMarker(cv::Mat(80, 80, CV_8UC1), {40, 40}, Eigen::Vector3f(190, 90, 40)), Error);
  FaintMarkerOptions bad;
  bad.min_peak = 0.1;  // below min_fraction
  EXPECT_THROW(bad.Check(), Error);
  bad = {};
  bad.half_window_px = 1;
  EXPECT_THROW(bad.Check(), Error);
}

}  // namespace
}  // namespace facecap
