// The centre of a sticker an occluder cuts (cut_blob.h): a synthetic disc cut by a straight edge or
// a curved lip at known positions; the visible centroid's error against the corrected centre's.
#include "facecap/tracking/cut_blob.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "facecap/core/error.h"
#include "facecap/tracking/colour_predicate.h"
#include "facecap/tracking/marker_detector.h"
#include "synthetic_images.h"

namespace facecap {
namespace {

using testing::Disc;

const cv::Vec3b kBlue(190, 90, 40);
// A lit lip: further from the sticker's colour than the skin (a marker fraction of about -0.3; the
// clean takes' lower lip reads -0.35 to -0.45 beside mouth_l).
const cv::Vec3b kLip(70, 220, 255);

// Paints the occluder over every pixel share (8x8 supersampled) where `inside(x, y)` holds.
template <typename Inside>
void Occlude(cv::Mat* img, Inside inside) {
  const int ss = 8;
  for (int y = 0; y < img->rows; ++y)
    for (int x = 0; x < img->cols; ++x) {
      int n = 0;
      for (int sy = 0; sy < ss; ++sy)
        for (int sx = 0; sx < ss; ++sx) n += inside(x - 0.5 + (sx + 0.5) / ss, y - 0.5 + (sy + 0.5) / ss);
      if (!n) continue;
      const double a = static_cast<double>(n) / (ss * ss);
      cv::Vec3b& p = img->at<cv::Vec3b>(y, x);
      for (int c = 0; c < 3; ++c) p[c] = cv::saturate_cast<uint8_t>((1 - a) * p[c] + a * kLip[c]);
    }
}

const MarkerCandidate* Nearest(const std::vector<MarkerCandidate>& cands, const Eigen::Vector2d& p) {
  const MarkerCandidate* best = nullptr;
  for (const MarkerCandidate& c : cands)
    if ((c.centre_px - p).norm() < 4 && (!best || (c.centre_px - p).norm() < (best->centre_px - p).norm())) best = &c;
  return best;
}

// Cuts of 15-35 % by a straight edge at several angles, and by a curved lip (radius 12 px).
TEST(CutBlob, CorrectsTheCentreOfACutDisc) {
  const ColourPredicate blue = ColourPredicate::LoadPresetOrFile("blue");
  const double radius = 3.4;
  double before = 0, after = 0;
  int trials = 0, fitted = 0;
  for (int k = 0; k < 12; ++k) {
    cv::Mat img = testing::SkinBackground(40, 40, 1.0, k + 1);
    const Eigen::Vector2d centre(20.2 + 0.11 * k, 19.7 - 0.07 * k);
    DrawDisc(&img, Disc{centre, radius, kBlue});
    const double angle = 0.6 * k;  // the cut's side
    const Eigen::Vector2d n(std::cos(angle), std::sin(angle));
    const double d = radius * (0.15 + 0.05 * (k % 4));  // the edge's distance from the centre
    if (k % 3 == 2) {
      const Eigen::Vector2d lip_centre = centre + (d + 12.0) * n;  // a lip curving round the sticker
      Occlude(&img, [&](double x, double y) { return (Eigen::Vector2d(x, y) - lip_centre).norm() <= 12.0; });
    } else {
      Occlude(&img, [&](double x, double y) { return (Eigen::Vector2d(x, y) - centre).dot(n) >= d; });
    }
    const std::vector<MarkerCandidate> cands = DetectMarkers(img, blue);
    const MarkerCandidate* c = Nearest(cands, centre);
    ASSERT_NE(c, nullptr) << "case " << k;
    ++trials;
    const auto fit = FitCutBlob(img, *c, M_PI * radius * radius);
    const double e0 = (c->centre_px - centre).norm();
    const double e1 = fit ? (fit->centre_px - centre).norm() : e0;
    fitted += fit.has_value();
    if (fit) {
      EXPECT_GT(fit->cut_normal.dot(n), 0.7) << "case " << k;  // the occluder's side
    }
    std::printf("  case %2d: cut at %.2f px, %s centre error %.3f -> %.3f px\n", k, d,
                k % 3 == 2 ? "curved" : "straight", e0, e1);
    before += e0 / 12;
    after += e1 / 12;
  }
  std::printf("cut discs: %d of %d fitted; centre error %.3f px (centroid) -> %.3f px\n", fitted, trials, before,
              after);
  EXPECT_EQ(fitted, trials);
  EXPECT_GT(before, 0.4);  // the bias it exists for
  EXPECT_LT(after, 0.5 * before);
}

TEST(CutBlob, LeavesAWholeDiscAndATinyBlobAlone) {
  const ColourPredicate blue = ColourPredicate::LoadPresetOrFile("blue");
  cv::Mat img = testing::SkinBackground(40, 40, 1.0, 3);
  const Eigen::Vector2d centre(20.3, 19.6);
  DrawDisc(&img, Disc{centre, 3.4, kBlue});
  const std::vector<MarkerCandidate> cands = DetectMarkers(img, blue);
  const MarkerCandidate* c = Nearest(cands, centre);
  ASSERT_NE(c, nullptr);
  // Whole: no occluder beside it, or no area missing: the centroid stays.
  const auto whole = FitCutBlob(img, *c, M_PI * 3.4 * 3.4);
  if (whole) {
    EXPECT_LT((whole->centre_px - c->centre_px).norm(), 0.15);
  }
  const auto not_smaller = FitCutBlob(img, *c, 0.5 * c->area_px);
  if (not_smaller) {
    EXPECT_EQ(not_smaller->centre_px, c->centre_px);
  }
  // A speck: nothing to read.
  MarkerCandidate speck = *c;
  speck.area_px = 5;
  EXPECT_FALSE(FitCutBlob(img, speck, 40).has_value());
  // No colours (predicate weighting): nothing to read.
  MarkerCandidate plain = *c;
  plain.marker_bgr.setZero();
  EXPECT_FALSE(FitCutBlob(img, plain, 40).has_value());
}

TEST(CutBlob, RejectsBadInput) {
  MarkerCandidate c;
  c.area_px = 30;
  c.box = cv::Rect(10, 10, 6, 6);
  EXPECT_THROW(FitCutBlob(cv::Mat(), c, 40), Error);
  EXPECT_THROW(FitCutBlob(cv::Mat(40, 40, CV_8UC1, cv::Scalar(0)), c, 40), Error);
  CutBlobOptions bad;
  bad.max_missing = 1.0;
  EXPECT_THROW(FitCutBlob(cv::Mat(40, 40, CV_8UC3, cv::Scalar(0, 0, 0)), c, 40, bad), Error);
}

}  // namespace
}  // namespace facecap
