#include "facecap/tracking/stereo_pair_memo.h"

#include <cstring>

#include "facecap/tracking/stereo_matching.h"

namespace facecap {
namespace {

// Bit-for-bit equality (not ==: -0.0 and 0.0 differ here, so a hit is always the same input).
bool Same(const Eigen::Vector2d& a, const Eigen::Vector2d& b) { return std::memcmp(a.data(), b.data(), 16) == 0; }
bool Same(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }
bool Same(const TriangulationOptions& a, const TriangulationOptions& b) {
  return Same(a.min_ray_angle_rad, b.min_ray_angle_rad) && Same(a.min_depth_mm, b.min_depth_mm) &&
         a.max_iterations == b.max_iterations && a.refine == b.refine;
}

}  // namespace

void StereoPairMemo::Clear() {
  rig_ = nullptr;
  triangulated_.clear();
  epipolar_.clear();
}

void StereoPairMemo::UseRig(const StereoRig& rig) {
  if (rig_ == &rig) return;
  Clear();
  rig_ = &rig;
}

const std::optional<StereoPoint>& StereoPairMemo::Triangulate(const StereoRig& rig, const Eigen::Vector2d& left_px,
                                                              const Eigen::Vector2d& right_px,
                                                              const TriangulationOptions& options) {
  UseRig(rig);
  for (const Triangulated& t : triangulated_)
    if (Same(t.l, left_px) && Same(t.r, right_px) && Same(t.options, options)) return t.point;
  // Not memoised: computed (a throw for bad input leaves the memo as it was).
  std::optional<StereoPoint> point = TriangulateStereo(rig, left_px, right_px, options);
  ++computed_;
  triangulated_.push_back({left_px, right_px, options, std::move(point)});
  return triangulated_.back().point;
}

double StereoPairMemo::EpipolarDistance(const StereoRig& rig, const Eigen::Vector2d& left_px,
                                        const Eigen::Vector2d& right_px) {
  UseRig(rig);
  for (const Epipolar& e : epipolar_)
    if (Same(e.l, left_px) && Same(e.r, right_px)) return e.distance_px;
  const double d = EpipolarDistancePx(rig, left_px, right_px);
  ++computed_;
  epipolar_.push_back({left_px, right_px, d});
  return d;
}

}  // namespace facecap
