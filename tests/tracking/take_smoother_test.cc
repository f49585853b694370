// The zero-phase take smoother and the pose filter (issue 11): no lag on a moving head, noise
// reduced, gaps and segment changes respected, bad input rejected.
#include "facecap/tracking/take_smoother.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <nlohmann/json.hpp>
#include <random>

#include "facecap/core/error.h"
#include "facecap/tracking/temporal_filter.h"

namespace facecap {
namespace {

Rigid3d HeadAt(double t) {  // turning 0.6 rad/s peak, swaying 15 mm
  Rigid3d p;
  p.R = Eigen::AngleAxisd(0.35 * std::sin(1.7 * t), Eigen::Vector3d::UnitY()).toRotationMatrix();
  p.t_mm = Eigen::Vector3d(15 * std::sin(0.9 * t), 0, 700);
  return p;
}
Eigen::Vector3d MarkerInHead(int m, double t) {  // expressions: up to ~25 mm/s
  return Eigen::Vector3d(20.0 * m, 5 * std::sin(3.0 * t + m), 80);
}

// A take of `frames` frames at 30 Hz with noisy raw positions (sigma_mm per axis), tracked with a
// pass-through filter: head-frame positions and the pose as the tracker reports them.
std::vector<TrackedFrame> NoisyTake(int frames, double sigma_mm, uint32_t seed,
                                    std::vector<std::vector<Eigen::Vector3d>>* truth) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0, sigma_mm);
  std::vector<TrackedFrame> out;
  for (int f = 0; f < frames; ++f) {
    const double t = f / 30.0;
    TrackedFrame tf;
    tf.index = f;
    tf.time_s = t;
    tf.template_initialised = tf.neutral_ready = true;
    // The pose as measured from noisy anchors: a small rotation and translation error.
    Rigid3d pose = HeadAt(t);
    pose.R = pose.R * Eigen::AngleAxisd(noise(rng) * 0.002, Eigen::Vector3d::UnitX()).toRotationMatrix();
    pose.t_mm += 0.5 * Eigen::Vector3d(noise(rng), noise(rng), noise(rng));
    tf.camera_from_head = tf.raw_camera_from_head = pose;
    std::vector<Eigen::Vector3d> tr;
    for (int m = 0; m < 3; ++m) {
      const Eigen::Vector3d in_camera = HeadAt(t) * MarkerInHead(m, t);
      tr.push_back(in_camera);
      TrackedMarker tm;
      tm.status = MarkerStatus::kTracked;
      tm.raw_point_in_left_mm = in_camera + Eigen::Vector3d(noise(rng), noise(rng), noise(rng));
      tm.point_in_left_mm = tm.raw_point_in_left_mm;
      tm.point_in_head_mm = pose.Inverse() * *tm.raw_point_in_left_mm;
      tm.divergence_mm = *tm.point_in_head_mm - Eigen::Vector3d(20.0 * m, 0, 80);
      tf.markers.push_back(tm);
    }
    truth->push_back(tr);
    out.push_back(tf);
  }
  return out;
}

double MeanError(const std::vector<TrackedFrame>& take, const std::vector<std::vector<Eigen::Vector3d>>& truth,
                 bool raw) {
  double sum = 0;
  int n = 0;
  for (size_t f = 0; f < take.size(); ++f)
    for (size_t m = 0; m < take[f].markers.size(); ++m) {
      const auto& p = raw ? take[f].markers[m].raw_point_in_left_mm : take[f].markers[m].point_in_left_mm;
      if (take[f].markers[m].status != MarkerStatus::kTracked || !p) continue;
      sum += (*p - truth[f][m]).norm(), ++n;
    }
  return sum / n;
}

TEST(TakeSmoother, LowersNoiseWithoutLagOnAMovingHead) {
  for (uint32_t seed : {1u, 2u, 3u}) {
    std::vector<std::vector<Eigen::Vector3d>> truth;
    std::vector<TrackedFrame> take = NoisyTake(150, 0.15, seed, &truth);
    const double raw = MeanError(take, truth, true);
    SmoothTakeZeroPhase(&take, 3);
    const double smoothed = MeanError(take, truth, false);
    EXPECT_LT(smoothed, 0.75 * raw) << "seed " << seed;
    EXPECT_NEAR(MeanError(take, truth, true), raw, 1e-12);  // the raw triangulation is kept
    // Zero phase: the signed error along the motion averages to ~0 (a causal filter lags behind).
    double along = 0;
    for (size_t f = 10; f + 10 < take.size(); ++f) {
      const Eigen::Vector3d v = truth[f + 1][2] - truth[f - 1][2];
      along += (*take[f].markers[2].point_in_left_mm - truth[f][2]).dot(v.normalized());
    }
    EXPECT_LT(std::abs(along / (take.size() - 20)), 0.03) << "seed " << seed;
    // Divergences follow the smoothed head-frame positions.
    const TrackedMarker& m = take[40].markers[1];
    EXPECT_NEAR((*m.point_in_head_mm - *m.divergence_mm - Eigen::Vector3d(20, 0, 80)).norm(), 0, 1e-9);
  }
}

TEST(TakeSmoother, CausalOneEuroLagsWhereTheSmootherDoesNot) {
  std::vector<std::vector<Eigen::Vector3d>> truth;
  std::vector<TrackedFrame> take = NoisyTake(150, 0.0, 1, &truth);
  FilterSettings mean3;
  mean3.kind = FilterKind::kMean3;
  PointFilter causal(mean3);
  double causal_err = 0;
  for (size_t f = 0; f < take.size(); ++f)
    causal_err += (causal.Update(*take[f].markers[2].raw_point_in_left_mm, take[f].time_s) - truth[f][2]).norm();
  SmoothTakeZeroPhase(&take, 3);
  EXPECT_LT(MeanError(take, truth, false), 0.1 * causal_err / take.size());
}

TEST(TakeSmoother, WindowsStopAtGapsAndStateChanges) {
  std::vector<std::vector<Eigen::Vector3d>> truth;
  std::vector<TrackedFrame> take = NoisyTake(40, 0.0, 1, &truth);
  // Marker 0 hidden in frames 10..14 (carried at a stale place): the smoother must not use them.
  for (int f = 10; f <= 14; ++f) {
    TrackedMarker& m = take[f].markers[0];
    m.status = MarkerStatus::kCarried;
    m.point_in_head_mm = Eigen::Vector3d(500, 500, 500);
  }
  // The neutral reference completes at frame 25: a new head frame, another segment.
  for (int f = 0; f < 25; ++f) take[f].neutral_ready = false;
  SmoothTakeZeroPhase(&take, 3);
  for (int f : {8, 9, 15, 16, 24, 25})
    EXPECT_LT((*take[f].markers[0].point_in_left_mm - truth[f][0]).norm(), 0.05) << "frame " << f;
  // A carried marker keeps its carried head-frame position, recomposed with the smoothed pose.
  EXPECT_NEAR((*take[12].markers[0].point_in_head_mm - Eigen::Vector3d(500, 500, 500)).norm(), 0, 1e-9);
}

TEST(TakeSmoother, DegenerateAndBadInput) {
  std::vector<TrackedFrame> empty;
  EXPECT_NO_THROW(SmoothTakeZeroPhase(&empty, 3));
  std::vector<std::vector<Eigen::Vector3d>> truth;
  std::vector<TrackedFrame> one = NoisyTake(1, 0.1, 1, &truth);
  const Eigen::Vector3d before = *one[0].markers[0].point_in_left_mm;
  SmoothTakeZeroPhase(&one, 3);  // a single frame stays as measured (up to the pose recomposition)
  EXPECT_LT((*one[0].markers[0].point_in_left_mm - before).norm(), 1e-9);
  EXPECT_THROW(SmoothTakeZeroPhase(&one, 0), Error);
  EXPECT_THROW(SmoothTakeZeroPhase(&one, 16), Error);
  EXPECT_THROW(SmoothTakeZeroPhase(nullptr, 3), Error);
  std::vector<TrackedFrame> mixed = NoisyTake(3, 0.1, 1, &truth);
  mixed[1].markers.pop_back();
  EXPECT_THROW(SmoothTakeZeroPhase(&mixed, 3), Error);
}

TEST(PoseFilter, OneEuroFollowsATurnAndStillsJitter) {
  FilterSettings s;  // the live default
  ASSERT_EQ(s.kind, FilterKind::kOneEuro);
  PoseFilter filter(s);
  std::mt19937 rng(3);
  std::normal_distribution<double> noise(0, 0.002);
  double still_err = 0, raw_err = 0;
  for (int f = 0; f < 60; ++f) {  // at rest, jittering 0.002 rad
    Rigid3d p;
    p.R = Eigen::AngleAxisd(noise(rng), Eigen::Vector3d::UnitX()).toRotationMatrix();
    const Rigid3d out = filter.Update(p, f / 30.0);
    if (f > 20)
      still_err += RotationAngleBetween(out.R, Eigen::Matrix3d::Identity()),
          raw_err += RotationAngleBetween(p.R, Eigen::Matrix3d::Identity());
  }
  EXPECT_LT(still_err, 0.7 * raw_err);
  // A fast turn (2 rad/s): the filtered pose stays within 2 degrees of the head.
  double worst = 0;
  for (int f = 60; f < 90; ++f) {
    Rigid3d p;
    p.R = Eigen::AngleAxisd(2.0 * (f - 60) / 30.0, Eigen::Vector3d::UnitY()).toRotationMatrix();
    worst = std::max(worst, RotationAngleBetween(filter.Update(p, f / 30.0).R, p.R));
  }
  EXPECT_LT(worst, 2.0 * M_PI / 180);
  FilterSettings bad;
  bad.centred_half_window = 0;
  EXPECT_THROW(PoseFilter{bad}, Error);
}

TEST(FilterSettings, CentredRoundTripsAndPassesThroughLive) {
  FilterSettings s;
  s.kind = FilterKind::kCentred;
  s.centred_half_window = 5;
  const FilterSettings back = FilterSettings::FromJson(s.ToJson(), "test");
  EXPECT_EQ(back.kind, FilterKind::kCentred);
  EXPECT_EQ(back.centred_half_window, 5);
  EXPECT_EQ(FilterKindFromName("centred"), FilterKind::kCentred);
  PointFilter live(s);
  EXPECT_EQ(live.Update(Eigen::Vector3d(1, 2, 3), 0.0), Eigen::Vector3d(1, 2, 3));
  EXPECT_EQ(live.Update(Eigen::Vector3d(4, 5, 6), 0.1), Eigen::Vector3d(4, 5, 6));
}

}  // namespace
}  // namespace facecap
