#include "facecap/tracking/marker_detector.h"

#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

#include "facecap/core/error.h"
#include "facecap/tracking/colour_presets.h"
#include "synthetic_images.h"

namespace facecap {
namespace {

using testing::Disc;

const ColourPredicate& Blue() {
  static const ColourPredicate pred = TrainPresetPredicate(StickerColour::kBlue);
  return pred;
}

// Nearest candidate to a point, or nullptr.
const MarkerCandidate* Nearest(const std::vector<MarkerCandidate>& c, const Eigen::Vector2d& p) {
  const MarkerCandidate* best = nullptr;
  for (const auto& m : c)
    if (!best || (m.centre_px - p).norm() < (best->centre_px - p).norm()) best = &m;
  return best;
}

std::vector<Disc> RandomDiscs(int n, double r_lo, double r_hi, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> ux(30, 610), uy(30, 450), ur(r_lo, r_hi);
  std::vector<Disc> discs;
  while (static_cast<int>(discs.size()) < n) {
    Disc d{{ux(rng), uy(rng)}, ur(rng), StickerNominalBgr(StickerColour::kBlue)};
    bool clear = true;
    for (const Disc& o : discs) clear &= (o.centre_px - d.centre_px).norm() > 30;
    if (clear) discs.push_back(d);
  }
  return discs;
}

TEST(MarkerDetector, SubPixelCentroidsOnAntiAliasedDiscs) {
  cv::Mat img = testing::SkinBackground(640, 480, 3.0, 7);
  const auto discs = RandomDiscs(40, 3.0, 7.0, 8);
  for (const Disc& d : discs) testing::DrawDisc(&img, d);
  for (CentroidWeighting weighting : {CentroidWeighting::kContrast, CentroidWeighting::kPredicate}) {
    DetectionOptions opt;
    opt.weighting = weighting;
    const auto found = DetectMarkers(img, Blue(), opt);
    EXPECT_EQ(found.size(), discs.size());
    double sum_err = 0, max_err = 0;
    for (const Disc& d : discs) {
      const MarkerCandidate* m = Nearest(found, d.centre_px);
      ASSERT_NE(m, nullptr);
      const double e = (m->centre_px - d.centre_px).norm();
      sum_err += e;
      max_err = std::max(max_err, e);
      EXPECT_NEAR(m->area_px, M_PI * d.radius_px * d.radius_px, 0.35 * M_PI * d.radius_px * d.radius_px + 4);
      EXPECT_LT(m->elongation, 1.3);
    }
    const double mean_err = sum_err / discs.size();
    RecordProperty(weighting == CentroidWeighting::kContrast ? "contrast_mean_err_px" : "predicate_mean_err_px",
                   std::to_string(mean_err));
    if (weighting == CentroidWeighting::kContrast) {
      EXPECT_LT(mean_err, 0.02);
      EXPECT_LT(max_err, 0.06);
    } else {
      EXPECT_LT(mean_err, 0.12);
      EXPECT_LT(max_err, 0.35);
    }
  }
}

TEST(MarkerDetector, StrideOneAndTwoAgree) {
  cv::Mat img = testing::SkinBackground(320, 240, 3.0, 11);
  std::vector<Disc> discs = {{{50.3, 60.7}, 4.0, StickerNominalBgr(StickerColour::kBlue)},
                             {{200.8, 120.1}, 2.6, StickerNominalBgr(StickerColour::kBlue)}};
  for (const Disc& d : discs) testing::DrawDisc(&img, d);
  DetectionOptions one, two;
  one.search_step = 1;
  const auto a = DetectMarkers(img, Blue(), one), b = DetectMarkers(img, Blue(), two);
  ASSERT_EQ(a.size(), 2u);
  ASSERT_EQ(b.size(), 2u);
  for (const Disc& d : discs)
    EXPECT_LT((Nearest(a, d.centre_px)->centre_px - Nearest(b, d.centre_px)->centre_px).norm(), 1e-9);
}

TEST(MarkerDetector, MergesASplitStickerAndGatesSpecksAndHair) {
  cv::Mat img = testing::SkinBackground(320, 240, 2.0, 12);
  const cv::Vec3b blue = StickerNominalBgr(StickerColour::kBlue);
  testing::DrawDisc(&img, {{100.0, 100.0}, 7.0, blue});
  // A skin-coloured crease through the sticker splits it in two components.
  cv::line(img, cv::Point(100, 90), cv::Point(100, 110), cv::Scalar(120, 150, 205), 2);
  // A speck (2 px) and a hair (long, thin, blue-dark).
  img.at<cv::Vec3b>(50, 50) = blue;
  img.at<cv::Vec3b>(50, 51) = blue;
  cv::line(img, cv::Point(200, 40), cv::Point(260, 70), cv::Scalar(blue), 2);

  DetectionOptions no_merge;
  no_merge.merge_distance_px = 0;
  const auto split = DetectMarkers(img, Blue(), no_merge);
  EXPECT_EQ(split.size(), 2u);  // two halves, each a plausible blob on its own
  const auto merged = DetectMarkers(img, Blue());
  ASSERT_EQ(merged.size(), 1u);
  EXPECT_LT((merged[0].centre_px - Eigen::Vector2d(100.0, 100.0)).norm(), 0.3);

  DetectionOptions no_median;
  no_median.median_filter = false;
  no_median.min_area_px = 1;
  no_median.max_elongation = 100;
  no_median.min_fill = 0;
  EXPECT_GE(DetectMarkers(img, Blue(), no_median).size(), 3u);  // without gating, junk gets through
}

// A sticker seen at a grazing angle (synthetic subject: eye_outer_r in the right view is ~1.5 px
// wide and 8 px tall, no pixel with a 3x3 majority around it) is still a marker: the median
// filter must not be what gates it out, while a 2 px speck and a hair still are.
TEST(MarkerDetector, GrazingStickerWithoutAMedianCoreIsFound) {
  cv::Mat img = testing::SkinBackground(320, 240, 2.0, 13);
  const cv::Vec3b blue = StickerNominalBgr(StickerColour::kBlue);
  // Tilted 80, 78 and 76 deg: 1.0-1.5 px wide, 6-7 px tall, one predicate-positive column.
  const std::vector<Disc> grazing = {
      {{80.0, 60.6}, 3.6, blue, 0.16}, {{160.1, 120.2}, 3.2, blue, 0.2}, {{240.2, 180.4}, 3.0, blue, 0.25}};
  for (const Disc& d : grazing) testing::DrawDisc(&img, d);
  testing::DrawDisc(&img, {{280.4, 100.3}, 1.6, blue});  // a round speck 3 px across: no median core
  cv::GaussianBlur(img, img, cv::Size(5, 5), 0.6);       // the optical blur of the virtual subject's cameras
  img.at<cv::Vec3b>(30, 250) = blue;                     // a 2 px speck
  img.at<cv::Vec3b>(30, 251) = blue;
  cv::line(img, cv::Point(20, 200), cv::Point(90, 215), cv::Scalar(blue), 1);  // a hair
  for (int step : {1, 2}) {
    DetectionOptions opt;
    opt.search_step = step;
    const auto found = DetectMarkers(img, Blue(), opt);
    EXPECT_EQ(found.size(), grazing.size()) << "search_step " << step;
    for (const Disc& d : grazing) {
      const MarkerCandidate* m = Nearest(found, d.centre_px);
      ASSERT_NE(m, nullptr);
      EXPECT_LT((m->centre_px - d.centre_px).norm(), 0.15) << "search_step " << step;
      // The weighted area is the projected (foreshortened) area, anti-aliased rim included.
      EXPECT_NEAR(m->area_px, M_PI * d.radius_px * d.radius_px * d.width_scale, 4.0);
      EXPECT_LT(m->area_px, 2 * opt.min_area_px);  // the old gate for core-less blobs dropped these
    }
  }
  // Without the shape test a core-less blob needs only min_area_px: the round speck gets through.
  DetectionOptions no_shape_test;
  no_shape_test.min_coreless_elongation = 1;
  EXPECT_EQ(DetectMarkers(img, Blue(), no_shape_test).size(), grazing.size() + 1);
}

// In regions the lattice (rows every 4, columns every 2) may step over a short sticker seen edge-on;
// every pixel near each region's centre (the predicted marker) is tested, so it is found there.
TEST(MarkerDetector, RegionCentresAreSearchedDensely) {
  cv::Mat img = testing::SkinBackground(320, 240, 2.0, 14);
  const cv::Vec3b blue = StickerNominalBgr(StickerColour::kBlue);
  const std::vector<Disc> grazing = {{{81.0, 61.0}, 3.4, blue, 0.2},
                                     {{161.0, 122.0}, 3.4, blue, 0.2},
                                     {{201.0, 183.0}, 3.4, blue, 0.2},
                                     {{61.0, 181.0}, 3.4, blue, 0.2}};
  for (const Disc& d : grazing) testing::DrawDisc(&img, d);
  cv::GaussianBlur(img, img, cv::Size(5, 5), 0.6);
  std::vector<cv::Rect> regions;
  for (const Disc& d : grazing)
    regions.emplace_back(static_cast<int>(d.centre_px.x()) - 24, static_cast<int>(d.centre_px.y()) - 24, 49, 49);
  DetectionOptions lattice_only;
  lattice_only.region_dense_half_px = 0;
  MarkerDetector dense, sparse(lattice_only);
  const auto with_core = dense.DetectInRegions(img, Blue(), regions);
  const auto without = sparse.DetectInRegions(img, Blue(), regions);
  RecordProperty("found_without_dense_centres", std::to_string(without.size()));
  EXPECT_EQ(with_core.size(), grazing.size());
  EXPECT_LT(without.size(), grazing.size());
  for (const Disc& d : grazing) EXPECT_LT((Nearest(with_core, d.centre_px)->centre_px - d.centre_px).norm(), 0.35);
}

TEST(MarkerDetector, RegionsFindTheSameCentroidsAsTheFullImage) {
  cv::Mat img = testing::SkinBackground(640, 480, 3.0, 21);
  const auto discs = RandomDiscs(12, 4.0, 6.0, 22);
  for (const Disc& d : discs) testing::DrawDisc(&img, d);
  MarkerDetector det;
  const auto full = det.Detect(img, Blue());
  std::vector<cv::Rect> regions;
  for (const Disc& d : discs)  // windows offset so some cut through the disc
    regions.emplace_back(static_cast<int>(d.centre_px.x()) - 4, static_cast<int>(d.centre_px.y()) - 14, 20, 20);
  const auto part = det.DetectInRegions(img, Blue(), regions);
  ASSERT_EQ(part.size(), discs.size());
  for (const Disc& d : discs) {
    const auto* a = Nearest(full, d.centre_px);
    const auto* b = Nearest(part, d.centre_px);
    EXPECT_LT((a->centre_px - b->centre_px).norm(), 1e-9);
  }
  // Regions with nothing in them, or fully outside the image, give nothing.
  EXPECT_TRUE(det.DetectInRegions(img, Blue(), {cv::Rect(5, 5, 10, 10), cv::Rect(-50, -50, 20, 20)}).empty());
}

// Stickers cut by the image's edges and corners (the last pixel of the buffer is marker colour:
// the 32-bit pixel reads must stop short of it) are found with centres inside the image.
TEST(MarkerDetector, StickersAtTheImageCorners) {
  cv::Mat img = testing::SkinBackground(160, 120, 2.0, 15);
  const cv::Vec3b blue = StickerNominalBgr(StickerColour::kBlue);
  const std::vector<Disc> corners = {
      {{157.0, 117.0}, 5.0, blue}, {{2.0, 2.0}, 5.0, blue}, {{157.0, 2.0}, 5.0, blue}, {{2.0, 117.0}, 5.0, blue}};
  for (const Disc& d : corners) testing::DrawDisc(&img, d);
  ASSERT_TRUE(Blue().Accepts(img.at<cv::Vec3b>(119, 159)));
  std::vector<cv::Rect> regions;
  for (const Disc& d : corners)
    regions.emplace_back(static_cast<int>(d.centre_px.x()) - 24, static_cast<int>(d.centre_px.y()) - 24, 49, 49);
  for (int step : {1, 2, 3}) {
    DetectionOptions opt;
    opt.search_step = opt.region_step = step;
    MarkerDetector det(opt);
    for (const auto& found : {det.Detect(img, Blue()), det.DetectInRegions(img, Blue(), regions)}) {
      EXPECT_EQ(found.size(), corners.size()) << "step " << step;
      for (const MarkerCandidate& m : found) {
        EXPECT_TRUE(m.centre_px.x() >= 0 && m.centre_px.y() >= 0 && m.centre_px.x() < 160 && m.centre_px.y() < 120);
        // Cut to about a quarter disc: the centroid lies in the visible part, within a radius.
        double nearest = 1e9;
        for (const Disc& d : corners) nearest = std::min(nearest, (m.centre_px - d.centre_px).norm());
        EXPECT_LT(nearest, 5.0);
      }
    }
  }
}

TEST(MarkerDetector, EmptySceneAndBadInput) {
  const cv::Mat img = testing::SkinBackground(160, 120, 4.0, 5);
  EXPECT_TRUE(DetectMarkers(img, Blue()).empty());
  EXPECT_THROW(DetectMarkers(cv::Mat(), Blue()), Error);
  EXPECT_THROW(DetectMarkers(cv::Mat(10, 10, CV_8UC1), Blue()), Error);
  EXPECT_THROW(DetectMarkers(img, ColourPredicate()), Error);
  DetectionOptions bad;
  bad.search_step = 0;
  EXPECT_THROW(MarkerDetector{bad}, Error);
  bad = {};
  bad.min_area_px = 10;
  bad.max_area_px = 5;
  EXPECT_THROW(bad.Check(), Error);
}

}  // namespace
}  // namespace facecap
