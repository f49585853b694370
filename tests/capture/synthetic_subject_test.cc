// The synthetic subject: marker centroids against truth projections (sub-pixel), hidden markers
// absent, occluder, determinism, rig geometry, deformation pass-through, truth JSON, bad input.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "facecap/capture/synthetic_subject.h"
#include "facecap/capture/test_head_mesh.h"
#include "facecap/core/error.h"

namespace facecap {
namespace {

SyntheticOptions CleanOptions() {
  SyntheticOptions o;
  o.noise_sigma = 0;
  o.blur_sigma_px = 0;
  return o;
}

Rigid3d FixedPose(double yaw_deg, double pitch_deg = 0) {
  Rigid3d m;
  m.R = RotationFromEulerXyz(pitch_deg * M_PI / 180, yaw_deg * M_PI / 180, 0);
  return m;
}

// Centroid of the marker's coverage recovered from the images: with a marker of constant colour M
// blended over the bare face I0 by coverage a, I = (1 - a) I0 + a M, so
// a = (I - I0).(M - I0) / |M - I0|^2 per pixel (M read at the disc centre). Window around `at`.
std::pair<Eigen::Vector2d, double> CoverageCentroid(const cv::Mat& with, const cv::Mat& without,
                                                    const Eigen::Vector2d& at, int radius) {
  const int cx = static_cast<int>(std::lround(at.x())), cy = static_cast<int>(std::lround(at.y()));
  const cv::Vec3b m8 = with.at<cv::Vec3b>(cy, cx);
  const Eigen::Vector3d M(m8[0], m8[1], m8[2]);
  double sw = 0, sx = 0, sy = 0;
  for (int y = std::max(0, cy - radius); y <= std::min(with.rows - 1, cy + radius); ++y)
    for (int x = std::max(0, cx - radius); x <= std::min(with.cols - 1, cx + radius); ++x) {
      const cv::Vec3b a = with.at<cv::Vec3b>(y, x), b = without.at<cv::Vec3b>(y, x);
      const Eigen::Vector3d I(a[0], a[1], a[2]), I0(b[0], b[1], b[2]);
      if ((I - I0).lpNorm<Eigen::Infinity>() == 0) continue;
      const Eigen::Vector3d d = M - I0;
      const double w = std::clamp((I - I0).dot(d) / std::max(d.squaredNorm(), 1.0), 0.0, 1.0);
      sw += w, sx += w * x, sy += w * y;
    }
  if (sw == 0) return {at, 0};
  return {{sx / sw, sy / sw}, sw};
}

struct CentroidErrors {
  double max_px = 0, mean_px = 0;
  int measured = 0;
};

// Renders frame 0 with and without markers and compares every fully visible marker's centroid
// with its truth projection in both images.
CentroidErrors MeasureCentroids(const SyntheticOptions& options, const HeadMotionFn& motion) {
  const Mesh head = MakeTestHead();
  SyntheticOptions bare = options;
  bare.draw_markers = false;
  const SyntheticSubject with(head, DefaultMarkerLayoutFor(head), options, motion);
  const SyntheticSubject without(head, DefaultMarkerLayoutFor(head), bare, motion);
  const SyntheticFrame a = with.Render(0), b = without.Render(0);
  CentroidErrors e;
  double sum = 0;
  for (const MarkerTruth& m : a.truth.markers) {
    for (int cam = 0; cam < 2; ++cam) {
      const MarkerView& v = cam == 0 ? m.left : m.right;
      if (!v.visible || v.visible_fraction < 1.0) continue;
      bool crowded = false;  // another drawn marker inside the measuring window
      for (const MarkerTruth& o : a.truth.markers) {
        const MarkerView& w = cam == 0 ? o.left : o.right;
        if (&o != &m && w.visible_fraction > 0 && (w.pixel - v.pixel).norm() < 14) crowded = true;
      }
      if (crowded) continue;
      const auto [c, weight] = CoverageCentroid(cam == 0 ? a.frame.left : a.frame.right,
                                                cam == 0 ? b.frame.left : b.frame.right, v.pixel, 7);
      EXPECT_GT(weight, 0) << m.name;
      const double err = (c - v.pixel).norm();
      e.max_px = std::max(e.max_px, err);
      sum += err;
      ++e.measured;
    }
  }
  e.mean_px = e.measured ? sum / e.measured : 0;
  return e;
}

TEST(SyntheticSubjectTest, MarkerCentroidsMatchTruthProjectionsSubPixel) {
  const CentroidErrors frontal = MeasureCentroids(CleanOptions(), [](int64_t, double) { return FixedPose(0); });
  const CentroidErrors turned = MeasureCentroids(CleanOptions(), [](int64_t, double) { return FixedPose(25, 10); });
  SyntheticOptions blurred = CleanOptions();
  blurred.blur_sigma_px = 0.8;
  const CentroidErrors soft = MeasureCentroids(blurred, DefaultHeadMotion);
  std::printf(
      "marker centroid vs truth projection: frontal max %.4f mean %.4f px (%d views); "
      "turned max %.4f mean %.4f px (%d); blurred max %.4f mean %.4f px (%d)\n",
      frontal.max_px, frontal.mean_px, frontal.measured, turned.max_px, turned.mean_px, turned.measured, soft.max_px,
      soft.mean_px, soft.measured);
  EXPECT_GE(frontal.measured, 20);  // 12 markers x 2 cameras, nearly all visible head-on
  EXPECT_GE(turned.measured, 12);
  EXPECT_LT(frontal.max_px, 0.05);
  EXPECT_LT(turned.max_px, 0.05);
  EXPECT_LT(soft.max_px, 0.05);
}

TEST(SyntheticSubjectTest, HiddenMarkersAreAbsentFromTheImage) {
  const Mesh head = MakeTestHead();
  SyntheticOptions o = CleanOptions();
  SyntheticOptions bare = o;
  bare.draw_markers = false;
  auto motion = [](int64_t, double) { return FixedPose(75); };  // the head turned well away
  const SyntheticSubject with(head, DefaultMarkerLayoutFor(head), o, motion);
  const SyntheticSubject without(head, DefaultMarkerLayoutFor(head), bare, motion);
  const SyntheticFrame a = with.Render(0), b = without.Render(0);
  int hidden_checked = 0, visible = 0;
  for (int cam = 0; cam < 2; ++cam) {
    for (const MarkerTruth& m : a.truth.markers) {
      const MarkerView& v = cam == 0 ? m.left : m.right;
      if (v.visible_fraction > 0) {
        ++visible;
        continue;
      }
      EXPECT_FALSE(v.visible);
      if (!v.in_image) continue;
      // Skip hidden markers whose projection lies near a drawn one.
      bool near_drawn = false;
      for (const MarkerTruth& o2 : a.truth.markers) {
        const MarkerView& w = cam == 0 ? o2.left : o2.right;
        if (w.visible_fraction > 0 && (w.pixel - v.pixel).norm() < 14) near_drawn = true;
      }
      if (near_drawn) continue;
      const auto [c, weight] = CoverageCentroid(cam == 0 ? a.frame.left : a.frame.right,
                                                cam == 0 ? b.frame.left : b.frame.right, v.pixel, 5);
      EXPECT_EQ(weight, 0) << m.name << " camera " << cam << " is hidden but drawn";
      ++hidden_checked;
    }
  }
  EXPECT_GE(hidden_checked, 3);
  EXPECT_GE(visible, 3);
}

TEST(SyntheticSubjectTest, OccluderHidesMarkersBehindIt) {
  const Mesh head = MakeTestHead();
  SyntheticOptions o = CleanOptions();
  o.occluder.enabled = true;
  o.occluder.first_frame = 0;
  o.occluder.last_frame = 20;
  auto motion = [](int64_t, double) { return FixedPose(0); };
  const SyntheticSubject subject(head, DefaultMarkerLayoutFor(head), o, motion);
  const SyntheticFrame mid = subject.Render(10);  // the hand in front of the face's centre
  EXPECT_TRUE(mid.truth.occluder_present);
  int hidden = 0;
  for (const MarkerTruth& m : mid.truth.markers) hidden += !m.left.visible;
  EXPECT_GE(hidden, 4);
  SyntheticOptions no_hand = o;
  no_hand.occluder.enabled = false;
  const SyntheticFrame clear = SyntheticSubject(head, DefaultMarkerLayoutFor(head), no_hand, motion).Render(10);
  int clear_visible = 0;
  for (const MarkerTruth& m : clear.truth.markers) clear_visible += m.left.visible;
  EXPECT_EQ(clear_visible, 12);
  EXPECT_FALSE(subject.Render(25).truth.occluder_present);  // gone after last_frame
  // A partly covered marker has a fraction strictly between 0 and 1 somewhere along the pass.
  bool partial = false;
  for (int f = 0; f <= 20 && !partial; f += 2)
    for (const MarkerTruth& m : subject.Render(f).truth.markers)
      partial |= m.left.visible_fraction > 0.05 && m.left.visible_fraction < 0.95;
  EXPECT_TRUE(partial);
}

TEST(SyntheticSubjectTest, SameSeedIdenticalDifferentSeedDiffers) {
  const Mesh head = MakeTestHead({75, 100, 90, 22, 11, -5, 32, 28});
  SyntheticOptions o;
  o.rig.width_px = 320;
  o.rig.height_px = 240;
  o.rig.focal_px = 385;
  o.seed = 42;
  const SyntheticFrame a = SyntheticSubject(head, DefaultMarkerLayoutFor(head), o).Render(3);
  const SyntheticFrame b = SyntheticSubject(head, DefaultMarkerLayoutFor(head), o).Render(3);
  EXPECT_EQ(cv::norm(a.frame.left, b.frame.left, cv::NORM_INF), 0);
  EXPECT_EQ(cv::norm(a.frame.right, b.frame.right, cv::NORM_INF), 0);
  o.seed = 43;
  const SyntheticFrame c = SyntheticSubject(head, DefaultMarkerLayoutFor(head), o).Render(3);
  EXPECT_GT(cv::norm(a.frame.left, c.frame.left, cv::NORM_L1), 0);
  // The noise is what it claims to be: sigma 2 grey levels (difference of two seeds: 2 * sqrt 2).
  cv::Mat diff;
  cv::subtract(a.frame.left, c.frame.left, diff, cv::noArray(), CV_32FC3);
  cv::Scalar mean, stddev;
  cv::meanStdDev(diff.reshape(1), mean, stddev);
  EXPECT_NEAR(stddev[0], 2.0 * std::sqrt(2.0), 0.4);
}

TEST(SyntheticSubjectTest, RigGeometryAndTruthConsistency) {
  const VirtualRig vr = MakeVirtualRig();
  EXPECT_NEAR(vr.rig.BaselineMm(), 120.0, 1e-9);
  EXPECT_NEAR(RotationAngleBetween(Eigen::Matrix3d::Identity(), vr.rig.right_from_left.R), 0.15, 1e-9);
  // The right camera sits at +x of the left one (in the left frame).
  EXPECT_GT(vr.rig.right_from_left.Inverse().t_mm.x(), 119.0);

  const Mesh head = MakeTestHead();
  const SyntheticSubject subject(head, DefaultMarkerLayoutFor(head), CleanOptions());
  const SyntheticFrame f = subject.Render(7);
  EXPECT_NEAR(f.truth.time_s, 7 / 30.0, 1e-12);
  EXPECT_EQ(f.frame.index, 7);
  for (const MarkerTruth& m : f.truth.markers) {
    const Eigen::Vector3d expect = f.truth.left_from_mesh * head.positions_mm[m.vertex].cast<double>();
    EXPECT_LT((m.position_mm - expect).norm(), 1e-4);
    EXPECT_LT((*subject.rig().left.Project(m.position_mm) - m.left.pixel).norm(), 1e-9);
    EXPECT_LT((*subject.rig().right.Project(subject.rig().right_from_left * m.position_mm) - m.right.pixel).norm(),
              1e-9);
    EXPECT_GT(m.position_mm.z(), 550);  // the face is ~65 cm away
    EXPECT_LT(m.position_mm.z(), 760);
  }
  // At rest the front of the face is face_distance_mm from the rig centre.
  const SyntheticSubject still(head, DefaultMarkerLayoutFor(head), CleanOptions(),
                               [](int64_t, double) { return Rigid3d{}; });
  const SyntheticFrame r = still.Render(0);
  const Eigen::Vector3d tip_centre = still.left_from_centre().Inverse() * r.truth.markers[5].position_mm;  // nose_tip
  EXPECT_NEAR(tip_centre.z(), 650.0, 2.0);
  EXPECT_NEAR(tip_centre.x(), 0.0, 2.0);
}

TEST(SyntheticSubjectTest, DeformationIsAppliedAndContractionsPassThrough) {
  const Mesh head = MakeTestHead();
  std::vector<MarkerSpec> markers = DefaultMarkerLayoutFor(head);
  const int chin = markers[10].vertex;
  auto deform = [&](int64_t frame, double) {
    Deformation d;
    d.positions_mm = head.positions_mm;
    d.positions_mm[chin].y() -= 5.0f * static_cast<float>(frame);  // jaw opening, mesh -Y
    d.contractions = {0.1 * frame, 0.5};
    return d;
  };
  auto still = [](int64_t, double) { return Rigid3d{}; };
  const SyntheticSubject subject(head, markers, CleanOptions(), still, deform);
  const SyntheticFrame f0 = subject.Render(0), f2 = subject.Render(2);
  const Eigen::Vector3d moved = f2.truth.markers[10].position_mm - f0.truth.markers[10].position_mm;
  const Eigen::Vector3d expect = f0.truth.left_from_mesh.R * Eigen::Vector3d(0, -10, 0);
  EXPECT_LT((moved - expect).norm(), 1e-3);
  EXPECT_EQ(f2.truth.contractions, (std::vector<double>{0.2, 0.5}));
  auto bad = [&](int64_t, double) {
    Deformation d;
    d.positions_mm.resize(3);
    return d;
  };
  const SyntheticSubject broken(head, markers, CleanOptions(), still, bad);
  EXPECT_THROW(broken.Render(0), Error);
}

TEST(SyntheticSubjectTest, TruthJsonRoundTripAndMalformed) {
  const Mesh head = MakeTestHead();
  const SyntheticSubject subject(head, DefaultMarkerLayoutFor(head), CleanOptions());
  SyntheticTruth t = subject.Render(4).truth;
  t.contractions = {0.25};
  const SyntheticTruth back = SyntheticTruthFromJson(SyntheticTruthToJson(t), "truth");
  ASSERT_EQ(back.markers.size(), t.markers.size());
  EXPECT_EQ(back.frame, 4);
  EXPECT_LT((back.markers[3].position_mm - t.markers[3].position_mm).norm(), 1e-9);
  EXPECT_LT((back.markers[3].right.pixel - t.markers[3].right.pixel).norm(), 1e-9);
  EXPECT_EQ(back.markers[3].left.visible, t.markers[3].left.visible);
  EXPECT_LT((back.left_from_mesh.R - t.left_from_mesh.R).norm(), 1e-12);
  EXPECT_EQ(back.contractions, t.contractions);
  nlohmann::json j = SyntheticTruthToJson(t);
  j["markers"][2].erase("position_mm");
  try {
    SyntheticTruthFromJson(j, "truth/000004.json");
    ADD_FAILURE() << "accepted a marker without position";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("markers[2]: field 'position_mm'"), std::string::npos) << e.what();
  }
  EXPECT_THROW(SyntheticTruthFromJson(nlohmann::json::array(), "t"), Error);
}

TEST(SyntheticSubjectTest, BadInputThrows) {
  const Mesh head = MakeTestHead({75, 100, 90, 22, 11, -5, 16, 16});
  EXPECT_THROW(SyntheticSubject(Mesh{}, {}), Error);
  std::vector<MarkerSpec> markers(1);
  markers[0].name = "x";
  markers[0].vertex = head.VertexCount();
  EXPECT_THROW(SyntheticSubject(head, markers), Error);
  SyntheticOptions o;
  o.marker_supersample = 1;
  EXPECT_THROW(SyntheticSubject(head, {}, o), Error);
  o = {};
  o.rig.baseline_mm = 0;
  EXPECT_THROW(SyntheticSubject(head, {}, o), Error);
  o = {};
  o.occluder.enabled = true;
  o.occluder.last_frame = o.occluder.first_frame;
  EXPECT_THROW(SyntheticSubject(head, {}, o), Error);
  // Degenerate: no markers at all still renders a face.
  SyntheticOptions small;
  small.rig.width_px = 160;
  small.rig.height_px = 120;
  small.rig.focal_px = 190;
  const SyntheticFrame f = SyntheticSubject(head, {}, small).Render(0);
  EXPECT_TRUE(f.frame.IsValid());
  EXPECT_TRUE(f.truth.markers.empty());
  cv::Scalar mean = cv::mean(f.frame.left);
  EXPECT_GT(mean[2], mean[0]);  // skin is redder than blue: the face was drawn
}

TEST(TestHeadMeshTest, OutwardNormalsAndBadOptions) {
  const Mesh head = MakeTestHead();
  const std::vector<Eigen::Vector3f> normals = ComputeVertexNormals(head);
  int outward = 0;
  for (int i = 0; i < head.VertexCount(); ++i) outward += normals[i].dot(head.positions_mm[i]) > 0;
  EXPECT_GT(outward, head.VertexCount() * 0.98);
  EXPECT_TRUE(AnalyseTopology(head).IsConsistentlyOriented());
  TestHeadOptions bad;
  bad.columns = 2;
  EXPECT_THROW(MakeTestHead(bad), Error);
  bad = {};
  bad.half_depth_mm = -1;
  EXPECT_THROW(MakeTestHead(bad), Error);
}

}  // namespace
}  // namespace facecap
