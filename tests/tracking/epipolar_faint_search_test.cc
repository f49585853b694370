// Faint stickers found along the epipolar segment of the other view's whole blob (issue 11,
// session 7): the shaded side of a turned face, where the window search of faint_marker.h fails
// beside the face's silhouette.
#include "facecap/tracking/epipolar_faint_search.h"

#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

#include "facecap/core/error.h"
#include "facecap/tracking/colour_predicate.h"
#include "facecap/tracking/faint_marker.h"
#include "facecap/tracking/hard_takes.h"
#include "facecap/tracking/marker_detector.h"
#include "facecap/tracking/marker_tracker.h"
#include "synthetic_images.h"

namespace facecap {
namespace {

using testing::Disc;

// The shaded side of a turned face: skin darkening towards the silhouette at silhouette_x, the
// synthetic subject's dark backdrop beyond it.
cv::Mat DarkSide(double silhouette_x) {
  cv::Mat img(80, 80, CV_8UC3);
  for (int y = 0; y < 80; ++y)
    for (int x = 0; x < 80; ++x) {
      const double shade = 0.55 - 0.002 * x;
      img.at<cv::Vec3b>(y, x) =
          x < silhouette_x ? cv::Vec3b(cv::saturate_cast<uchar>(110 * shade), cv::saturate_cast<uchar>(145 * shade),
                                       cv::saturate_cast<uchar>(205 * shade))
                           : cv::Vec3b(62, 72, 80);
    }
  return img;
}

const cv::Vec3b kDarkBlue(84, 55, 47);  // the fast take's stickers on the dark side (light ~0.4)
const Eigen::Vector3f kDarkBlueF(84, 55, 47);

// A sticker 1-2 px inside the silhouette, turned ~75 deg (2 px wide, 7 px tall), light 0.4, noise
// sigma 5, on a horizontal epipolar segment 3 px long through it: found, on the line, within 0.3 px.
TEST(EpipolarFaintSearch, FindsStickersAtTheSilhouetteOnTheDarkSide) {
  int found = 0, trials = 0;
  double worst = 0;
  for (uint32_t seed = 1; seed <= 10; ++seed) {
    const Eigen::Vector2d centre(40.2 + 0.06 * seed, 40.3 - 0.05 * seed);
    cv::Mat img = DarkSide(centre.x() + 1.2 + 0.1 * seed);
    DrawDisc(&img, Disc{centre, 3.5, kDarkBlue, 0.28});
    img = testing::BlurredNoisy(img, 0.6, 5.0, seed);
    ++trials;
    const Eigen::Vector2d from = centre + Eigen::Vector2d(-1.1 - 0.1 * seed, 0.05), to = from + Eigen::Vector2d(3, 0);
    const auto m = FindFaintMarkerOnEpipolar(img, from, to, kDarkBlueF);
    if (!m) continue;
    ++found;
    EXPECT_TRUE(m->faint && m->on_epipolar);
    EXPECT_NEAR(m->centre_px.y(), from.y(), 1e-9) << "on the segment's line";
    worst = std::max(worst, std::abs(m->centre_px.x() - centre.x()));
  }
  std::printf("at the silhouette: %d of %d found, worst error along the line %.3f px\n", found, trials, worst);
  EXPECT_GE(found, trials - 1);
  EXPECT_LT(worst, 0.3);
}

// No sticker: the silhouette itself (skin against the dark backdrop) crossing the segment, bare
// dark skin, noise in a dim window, a long blue edge along the segment: nothing. (Against one
// background plane the backdrop beside lit skin reads as half a blue marker.)
TEST(EpipolarFaintSearch, IgnoresTheSilhouetteNoiseAndEdges) {
  for (uint32_t seed = 1; seed <= 8; ++seed) {
    const Eigen::Vector2d from(38.5 + 0.1 * seed, 40.2), to(42.5 + 0.1 * seed, 40.2);
    const cv::Mat silhouette = testing::BlurredNoisy(DarkSide(40.5 + 0.1 * seed), 0.6, 5.0, seed);
    EXPECT_FALSE(FindFaintMarkerOnEpipolar(silhouette, from, to, kDarkBlueF)) << "silhouette, seed " << seed;
    const cv::Mat skin = testing::BlurredNoisy(DarkSide(90), 0.6, 5.0, seed);
    EXPECT_FALSE(FindFaintMarkerOnEpipolar(skin, from, to, kDarkBlueF)) << "skin, seed " << seed;
    const cv::Mat dim = testing::BlurredNoisy(cv::Mat(80, 80, CV_8UC3, cv::Scalar(40, 50, 62)), 0.6, 5.0, seed);
    EXPECT_FALSE(FindFaintMarkerOnEpipolar(dim, from, to, Eigen::Vector3f(60, 30, 30))) << "dim, seed " << seed;
    cv::Mat edge = DarkSide(90);
    cv::line(edge, {20, 40}, {60, 40}, cv::Scalar(kDarkBlue[0], kDarkBlue[1], kDarkBlue[2]), 1, cv::LINE_AA);
    edge = testing::BlurredNoisy(edge, 0.6, 5.0, seed);
    EXPECT_FALSE(FindFaintMarkerOnEpipolar(edge, from, to, kDarkBlueF)) << "edge, seed " << seed;
  }
}

// The hard take's own frames (fast seed 4, the ones the session-6 tracker missed): the other view's
// whole blob, its ray between 3 mm either side of a depth 1.5 mm off the truth (a prediction's
// error), projected into the view that misses the sticker, with the whole blob's colour. Found
// within 0.45 px along the line on at least 9 of 10 (measured: 10, worst 0.39 px; with per-channel
// medians in the ring's 2-means 0.29 px, at the CPU cost of the windows' detection), where the
// window search at the true pixel finds 3 (at most 4 allowed).
TEST(EpipolarFaintSearch, FindsTheFastTakesStickersTheWindowSearchMisses) {
  const ColourPredicate blue = ColourPredicate::LoadPresetOrFile("blue");
  const HardTake take = MakeHardTake(HardTakeKind::kFastLightNoiseHand, 4);
  const StereoRig& rig = take.subject->rig();
  const Eigen::Matrix3d& R = rig.right_from_left.R;
  const Eigen::Vector3d right_centre_in_left = -(R.transpose() * rig.right_from_left.t_mm);
  struct Case {
    int frame, marker;
    bool left_missing;
  };
  // cheek_l 6, brow_l 4, mouth_l 8 (left view dark); cheek_r 7, mouth_r 9 (right view dark).
  const Case cases[] = {{8, 6, true},  {11, 4, true},  {13, 4, true},  {18, 6, true},  {20, 8, true},
                        {21, 8, true}, {30, 7, false}, {32, 9, false}, {47, 9, false}, {101, 7, false}};
  int found = 0, window_found = 0;
  for (const Case& c : cases) {
    const SyntheticFrame f = take.subject->Render(c.frame);
    const MarkerTruth& t = f.truth.markers[c.marker];
    const cv::Mat& seen_img = c.left_missing ? f.frame.right : f.frame.left;
    const cv::Mat& dark_img = c.left_missing ? f.frame.left : f.frame.right;
    const Eigen::Vector2d seen_px = c.left_missing ? t.right.pixel : t.left.pixel;
    const Eigen::Vector2d dark_px = c.left_missing ? t.left.pixel : t.right.pixel;
    const MarkerCandidate* whole = nullptr;
    const std::vector<MarkerCandidate> seen = DetectMarkers(seen_img, blue);
    for (const MarkerCandidate& m : seen)
      if ((m.centre_px - seen_px).norm() < 0.6) whole = &m;
    ASSERT_TRUE(whole) << "frame " << c.frame << ": the other view sees " << t.name << " whole";
    // The ray of the whole blob (left camera frame), between the depths allowed.
    const CameraIntrinsics& cam = c.left_missing ? rig.right : rig.left;
    const Eigen::Vector2d u = cam.UndistortToNormalised(whole->centre_px);
    Eigen::Vector3d dir = Eigen::Vector3d(u.x(), u.y(), 1).normalized(), origin = Eigen::Vector3d::Zero();
    if (c.left_missing) dir = R.transpose() * dir, origin = right_centre_in_left;
    const double depth = dir.dot(t.position_mm - origin) + 1.5;
    auto project = [&](double d) {
      const Eigen::Vector3d p = origin + d * dir;
      return c.left_missing ? *rig.left.Project(p) : *rig.right.Project(rig.right_from_left * p);
    };
    const Eigen::Vector2d from = project(depth - 3), to = project(depth + 3);
    const Eigen::Vector3f colour = whole->marker_bgr;  // this surface's colour now (shading is view-independent)
    window_found += FindFaintMarker(dark_img, dark_px, colour).has_value();
    const auto m = FindFaintMarkerOnEpipolar(dark_img, from, to, colour);
    if (!m) continue;
    const Eigen::Vector2d along = (to - from).normalized();
    const double error = std::abs((m->centre_px - dark_px).dot(along));
    EXPECT_LT(error, 0.45) << "frame " << c.frame << " " << t.name;
    found += error < 0.45;
  }
  std::printf("fast seed 4: %d of 10 found along the epipolar segment; the window search at the truth: %d\n", found,
              window_found);
  EXPECT_GE(found, 9);
  EXPECT_LE(window_found, 4) << "the window search finds these: not the case this test is for";
}

TEST(EpipolarFaintSearch, DegenerateAndBadInput) {
  cv::Mat img = DarkSide(90);
  DrawDisc(&img, Disc{{40, 40}, 3.5, kDarkBlue, 0.3});
  EXPECT_TRUE(FindFaintMarkerOnEpipolar(img, {39, 40}, {41, 40}, kDarkBlueF));
  // A segment of one point: the centroid itself.
  EXPECT_TRUE(FindFaintMarkerOnEpipolar(img, {40, 40}, {40, 40}, kDarkBlueF));
  // Leaving the image, too long, far from the sticker, a colour like the skin, not finite.
  EXPECT_FALSE(FindFaintMarkerOnEpipolar(img, {2, 40}, {4, 40}, kDarkBlueF));
  EXPECT_FALSE(FindFaintMarkerOnEpipolar(img, {10, 40}, {70, 40}, kDarkBlueF));
  EXPECT_FALSE(FindFaintMarkerOnEpipolar(img, {39, 48}, {41, 48}, kDarkBlueF));
  EXPECT_FALSE(FindFaintMarkerOnEpipolar(img, {39, 40}, {41, 40}, Eigen::Vector3f(58, 77, 108)));
  EXPECT_FALSE(FindFaintMarkerOnEpipolar(img, {NAN, 40}, {41, 40}, kDarkBlueF));
  EXPECT_THROW(FindFaintMarkerOnEpipolar(cv::Mat(), {39, 40}, {41, 40}, kDarkBlueF), Error);
  EXPECT_THROW(FindFaintMarkerOnEpipolar(cv::Mat(80, 80, CV_8UC1), {39, 40}, {41, 40}, kDarkBlueF), Error);
  EpipolarSearchOptions bad;
  bad.min_peak = 0.1;  // below min_fraction
  EXPECT_THROW(bad.Check(), Error);
  bad = {};
  bad.ring_radius_px = 1;
  EXPECT_THROW(bad.Check(), Error);
  bad = {};
  bad.band_half_px = 0;
  EXPECT_THROW(bad.Check(), Error);
}

// The tracker's options: on by default, off in the paper's configuration, kept by the setup
// file, a gate that is not positive refused.
TEST(EpipolarFaintSearch, TrackerOptions) {
  EXPECT_TRUE(TrackerOptions{}.epipolar_search);
  TrackerOptions o;
  o.epipolar_search = false;
  o.epipolar_gate_mm = 4.5;
  const TrackerOptions back = TrackerOptions::FromJson(o.ToJson(), "test");
  EXPECT_FALSE(back.epipolar_search);
  EXPECT_DOUBLE_EQ(back.epipolar_gate_mm, 4.5);
  o.epipolar_gate_mm = 0;
  EXPECT_THROW(o.Check(), Error);
  o = {};
  o.epipolar.max_extent_px = 0;
  EXPECT_THROW(o.Check(), Error);
}

}  // namespace
}  // namespace facecap
