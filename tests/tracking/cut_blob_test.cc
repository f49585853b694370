// The centre of a sticker an occluder cuts (cut_blob.h): synthetic discs and foreshortened,
// turned ellipses cut 10-45 % by a straight edge or a curved lip, with blur and noise, at known
// centres; the visible centroid's error against the fitted ellipse's centre. No expected area is
// given: the fit reads the sticker's shape from its uncut outline.
#include "facecap/tracking/cut_blob.h"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdio>
#include <functional>
#include <random>

#include "facecap/core/error.h"
#include "facecap/tracking/colour_predicate.h"
#include "facecap/tracking/marker_detector.h"
#include "facecap/tracking/marker_tracker.h"
#include "synthetic_images.h"

namespace facecap {
namespace {

const cv::Vec3b kBlue(190, 90, 40);
// A lit lip: further from the sticker's colour than the skin (a marker fraction of about -0.3; the
// clean takes' lower lip reads -0.35 to -0.45 beside mouth_l).
const cv::Vec3b kLip(70, 220, 255);

using Inside = std::function<bool(double, double)>;

// Paints `bgr` over every pixel share (8x8 supersampled) where `inside(x, y)` holds.
void Paint(cv::Mat* img, const Inside& inside, const cv::Vec3b& bgr) {
  const int ss = 8;
  for (int y = 0; y < img->rows; ++y)
    for (int x = 0; x < img->cols; ++x) {
      int n = 0;
      for (int sy = 0; sy < ss; ++sy)
        for (int sx = 0; sx < ss; ++sx) n += inside(x - 0.5 + (sx + 0.5) / ss, y - 0.5 + (sy + 0.5) / ss);
      if (!n) continue;
      const double a = static_cast<double>(n) / (ss * ss);
      cv::Vec3b& p = img->at<cv::Vec3b>(y, x);
      for (int c = 0; c < 3; ++c) p[c] = cv::saturate_cast<uint8_t>((1 - a) * p[c] + a * bgr[c]);
    }
}

struct Sticker {
  Eigen::Vector2d centre;
  double a = 3.5, b = 3.5, angle = 0;  // semi-axes (px), the a axis' direction
  bool Holds(double x, double y) const {
    const double dx = x - centre.x(), dy = y - centre.y();
    const double u = std::cos(angle) * dx + std::sin(angle) * dy, v = -std::sin(angle) * dx + std::cos(angle) * dy;
    return (u / a) * (u / a) + (v / b) * (v / b) <= 1;
  }
};

// The occluder: the half-plane n.(p - c) >= d, or a lip (a disc of radius lip_r) touching the
// line there and curving round the sticker.
Inside Occluder(const Sticker& s, const Eigen::Vector2d& n, double d, double lip_r) {
  if (lip_r <= 0) return [=](double x, double y) { return (Eigen::Vector2d(x, y) - s.centre).dot(n) >= d; };
  const Eigen::Vector2d lip_centre = s.centre + (d + lip_r) * n;
  return [=](double x, double y) { return (Eigen::Vector2d(x, y) - lip_centre).norm() <= lip_r; };
}

// The share of the sticker the occluder at d hides (sampled on a 1/16 px grid).
double HiddenShare(const Sticker& s, const Eigen::Vector2d& n, double d, double lip_r) {
  const Inside occ = Occluder(s, n, d, lip_r);
  int in = 0, hidden = 0;
  const double r = std::max(s.a, s.b) + 1;
  for (double y = s.centre.y() - r; y <= s.centre.y() + r; y += 1.0 / 16)
    for (double x = s.centre.x() - r; x <= s.centre.x() + r; x += 1.0 / 16)
      if (s.Holds(x, y)) ++in, hidden += occ(x, y);
  return in ? static_cast<double>(hidden) / in : 0;
}

// The occluder's offset d hiding `share` of the sticker (bisection).
double OffsetForShare(const Sticker& s, const Eigen::Vector2d& n, double share, double lip_r) {
  double lo = -std::max(s.a, s.b), hi = std::max(s.a, s.b);
  for (int it = 0; it < 20; ++it) {
    const double mid = 0.5 * (lo + hi);
    (HiddenShare(s, n, mid, lip_r) > share ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

const MarkerCandidate* Nearest(const std::vector<MarkerCandidate>& cands, const Eigen::Vector2d& p) {
  const MarkerCandidate* best = nullptr;
  for (const MarkerCandidate& c : cands)
    if ((c.centre_px - p).norm() < 4 && (!best || (c.centre_px - p).norm() < (best->centre_px - p).norm())) best = &c;
  return best;
}

struct Case {
  Sticker sticker;
  Eigen::Vector2d n;
  double share = 0, lip_r = 0, blur = 0, noise = 1;
};

// One random case per seed: a disc or an ellipse (axis ratio to 1.5, turned), cut 10-45 % from a
// random side, by a straight edge or a lip of radius 8-16 px, blur 0-0.7 px, noise 1-4.
Case RandomCase(uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0, 1);
  Case c;
  c.sticker.centre = {20 + u(rng), 20 + u(rng)};
  c.sticker.b = 3.2 + 1.3 * u(rng);
  c.sticker.a = c.sticker.b * (seed % 2 ? 1.0 : 1.0 + 0.5 * u(rng));
  c.sticker.angle = M_PI * u(rng);
  const double side = 2 * M_PI * u(rng);
  c.n = {std::cos(side), std::sin(side)};
  c.share = 0.10 + 0.35 * u(rng);
  c.lip_r = seed % 3 == 0 ? 0.0 : 8 + 8 * u(rng);
  c.blur = 0.7 * u(rng);
  c.noise = 1 + 3 * u(rng);
  return c;
}

cv::Mat Render(const Case& c, uint32_t seed, bool occlude = true) {
  cv::Mat img = testing::SkinBackground(40, 40, 0.0, seed);
  Paint(
      &img, [&](double x, double y) { return c.sticker.Holds(x, y); }, kBlue);
  if (occlude) Paint(&img, Occluder(c.sticker, c.n, OffsetForShare(c.sticker, c.n, c.share, c.lip_r), c.lip_r), kLip);
  return testing::BlurredNoisy(img, std::max(0.05, c.blur), c.noise, seed + 100);
}

// Cut by 10-30 %: most are fitted and their centres move most of the way to the truth; cut by
// 30-45 % (the widest chord near the cut): fitted or not, never further from the truth than the
// centroid.
TEST(CutBlob, FindsTheCentreOfCutDiscsAndEllipses) {
  const ColourPredicate blue = ColourPredicate::LoadPresetOrFile("blue");
  double before = 0, after = 0;
  int light = 0, fitted_light = 0, fitted_heavy = 0;
  for (uint32_t seed = 1; seed <= 24; ++seed) {
    const Case c = RandomCase(seed);
    const cv::Mat img = Render(c, seed);
    const std::vector<MarkerCandidate> cands = DetectMarkers(img, blue);
    const MarkerCandidate* blob = Nearest(cands, c.sticker.centre);
    ASSERT_NE(blob, nullptr) << "seed " << seed;
    const auto fit = FitCutBlob(img, *blob);
    const double e0 = (blob->centre_px - c.sticker.centre).norm();
    const double e1 = fit ? (fit->centre_px - c.sticker.centre).norm() : e0;
    if (fit) {
      EXPECT_GT(fit->cut_normal.dot(c.n), 0.9) << "seed " << seed;  // the occluder's side
      EXPECT_LT(e1, e0) << "seed " << seed;
      EXPECT_GT(fit->missing, 0.0);
    }
    std::printf("  seed %2u: %s %.0f %% hidden (%s), ellipse %.1f x %.1f, blur %.2f, noise %.1f: %.3f -> %.3f px\n",
                seed, fit ? "fitted" : "kept  ", 100 * c.share, c.lip_r > 0 ? "lip" : "straight", c.sticker.a,
                c.sticker.b, c.blur, c.noise, e0, e1);
    if (c.share <= 0.3) {
      ++light, fitted_light += fit.has_value();
      before += e0, after += e1;
    } else {
      fitted_heavy += fit.has_value();
    }
  }
  std::printf("cut 10-30 %%: %d of %d fitted, centre error %.3f px (centroid) -> %.3f px; cut 30-45 %%: %d fitted\n",
              fitted_light, light, before / light, after / light, fitted_heavy);
  EXPECT_GE(light, 12);
  EXPECT_GE(fitted_light, 3 * light / 4);
  EXPECT_GT(before / light, 0.4);  // the bias it exists for
  EXPECT_LT(after, 0.4 * before);
}

// Whole stickers, alone or beside an occluder 1.5 px away, keep their centroid.
TEST(CutBlob, LeavesWholeStickersAlone) {
  const ColourPredicate blue = ColourPredicate::LoadPresetOrFile("blue");
  for (uint32_t seed = 1; seed <= 8; ++seed) {
    const Case c = RandomCase(seed);
    for (bool beside : {false, true}) {
      cv::Mat img = testing::SkinBackground(40, 40, 0.0, seed);
      Paint(
          &img, [&](double x, double y) { return c.sticker.Holds(x, y); }, kBlue);
      if (beside) {
        // The edge 1.5 px beyond the sticker's extent along n.
        double reach = 0;
        for (double t = 0; t < 2 * M_PI; t += 0.01) {
          const Eigen::Vector2d p(c.sticker.a * std::cos(t), c.sticker.b * std::sin(t));
          const Eigen::Vector2d q(std::cos(c.sticker.angle) * p.x() - std::sin(c.sticker.angle) * p.y(),
                                  std::sin(c.sticker.angle) * p.x() + std::cos(c.sticker.angle) * p.y());
          reach = std::max(reach, q.dot(c.n));
        }
        Paint(&img, Occluder(c.sticker, c.n, reach + 1.5, 0), kLip);
      }
      img = testing::BlurredNoisy(img, std::max(0.05, c.blur), c.noise, seed + 100);
      const std::vector<MarkerCandidate> cands = DetectMarkers(img, blue);
      const MarkerCandidate* blob = Nearest(cands, c.sticker.centre);
      ASSERT_NE(blob, nullptr) << "seed " << seed;
      const auto fit = FitCutBlob(img, *blob);
      if (fit) {
        EXPECT_LT((fit->centre_px - blob->centre_px).norm(), 0.15) << "seed " << seed << (beside ? " beside" : "");
      }
    }
  }
}

// A speck, a sticker cut by more than half, and a blob without colours: nothing is read.
TEST(CutBlob, RefusesWhatItCannotRead) {
  const ColourPredicate blue = ColourPredicate::LoadPresetOrFile("blue");
  Case tiny = RandomCase(3);
  tiny.sticker.a = tiny.sticker.b = 1.6;
  tiny.share = 0.3;
  tiny.blur = 0.3;
  const cv::Mat tiny_img = Render(tiny, 3);
  for (const MarkerCandidate& c : DetectMarkers(tiny_img, blue)) EXPECT_FALSE(FitCutBlob(tiny_img, c).has_value());
  int refused = 0, cases = 0;
  for (uint32_t seed = 1; seed <= 6; ++seed) {
    Case c = RandomCase(seed);
    c.share = 0.65;
    const cv::Mat img = Render(c, seed);
    for (const MarkerCandidate& blob : DetectMarkers(img, blue)) {
      if ((blob.centre_px - c.sticker.centre).norm() > 6) continue;
      ++cases;
      const auto fit = FitCutBlob(img, blob);
      // More than half hidden: the uncut arc is under half the ellipse; refused, or at worst no
      // further from the truth than the centroid.
      if (!fit) {
        ++refused;
      } else {
        EXPECT_LT((fit->centre_px - c.sticker.centre).norm(), (blob.centre_px - c.sticker.centre).norm() + 0.1);
      }
    }
  }
  EXPECT_GE(refused, cases / 2);
  const Case whole = RandomCase(5);
  const cv::Mat img = Render(whole, 5);
  const std::vector<MarkerCandidate> cands = DetectMarkers(img, blue);
  const MarkerCandidate* blob = Nearest(cands, whole.sticker.centre);
  ASSERT_NE(blob, nullptr);
  MarkerCandidate plain = *blob;  // predicate weighting: no colours
  plain.marker_bgr.setZero();
  plain.background_bgr.setZero();
  EXPECT_FALSE(FitCutBlob(img, plain).has_value());
  MarkerCandidate nan = *blob;
  nan.centre_px.x() = std::nan("");
  EXPECT_FALSE(FitCutBlob(img, nan).has_value());
}

TEST(CutBlob, RejectsBadInput) {
  MarkerCandidate c;
  c.area_px = 30;
  c.box = cv::Rect(10, 10, 6, 6);
  EXPECT_THROW(FitCutBlob(cv::Mat(), c), Error);
  EXPECT_THROW(FitCutBlob(cv::Mat(40, 40, CV_8UC1, cv::Scalar(0)), c), Error);
  CutBlobOptions bad;
  bad.max_missing = 1.0;
  EXPECT_THROW(FitCutBlob(cv::Mat(40, 40, CV_8UC3, cv::Scalar(0, 0, 0)), c, bad), Error);
  bad = {};
  bad.min_missing = 0.6;  // above max_missing
  EXPECT_THROW(FitCutBlob(cv::Mat(40, 40, CV_8UC3, cv::Scalar(0, 0, 0)), c, bad), Error);
  bad = {};
  bad.max_rms_px = 0;
  EXPECT_THROW(FitCutBlob(cv::Mat(40, 40, CV_8UC3, cv::Scalar(0, 0, 0)), c, bad), Error);
}

// The tracker's option: on by default, off in the paper's configuration, kept by the setup file;
// bad cut options refused by the tracker's check.
TEST(CutBlob, TrackerOptions) {
  EXPECT_TRUE(TrackerOptions{}.cut_centre);
  EXPECT_FALSE(TrackerOptions::Paper().cut_centre);
  TrackerOptions o;
  o.cut_centre = false;
  EXPECT_FALSE(TrackerOptions::FromJson(o.ToJson(), "test").cut_centre);
  o.cut.min_shift_px = -1;
  EXPECT_THROW(o.Check(), Error);
}

}  // namespace
}  // namespace facecap
