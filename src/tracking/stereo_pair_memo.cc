#include "facecap/tracking/stereo_pair_memo.h"

#include <cstring>

#include "facecap/core/error.h"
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
  undistorted_.clear();
  fundamental_.reset();
}

void StereoPairMemo::UseRig(const StereoRig& rig) {
  if (rig_ == &rig) return;
  Clear();
  rig_ = &rig;
}

std::optional<StereoPoint> StereoPairMemo::Triangulate(const StereoRig& rig, const Eigen::Vector2d& left_px,
                                                       const Eigen::Vector2d& right_px,
                                                       const TriangulationOptions& options) {
  UseRig(rig);
  for (const Triangulated& t : triangulated_)
    if (Same(t.l, left_px) && Same(t.r, right_px) && Same(t.options, options)) return t.point;
  // Not memoised: computed as TriangulateStereo does (its checks, in its order, then the
  // undistorted pixels into TriangulateUndistorted); a throw for bad input leaves the memo as it was.
  if (!left_px.allFinite() || !right_px.allFinite()) throw Error("triangulation: non-finite pixel coordinates");
  if (!rig.left.IsValid() || !rig.right.IsValid())
    throw Error("triangulation: the rig's intrinsics are invalid (focal lengths or image size)");
  std::optional<StereoPoint> point =
      TriangulateUndistorted(rig, UndistortedPixel(0, left_px), UndistortedPixel(1, right_px), options);
  ++computed_;
  triangulated_.push_back({left_px, right_px, options, std::move(point)});
  return triangulated_.back().point;
}

double StereoPairMemo::EpipolarDistance(const StereoRig& rig, const Eigen::Vector2d& left_px,
                                        const Eigen::Vector2d& right_px) {
  UseRig(rig);
  for (const Epipolar& e : epipolar_)
    if (Same(e.l, left_px) && Same(e.r, right_px)) return e.distance_px;
  // As EpipolarDistancePx: its check, then the undistorted pixels and the fundamental matrix.
  if (!rig.left.IsValid() || !rig.right.IsValid())
    throw Error("stereo: the rig's intrinsics are invalid (focal lengths or image size)");
  if (!fundamental_) fundamental_ = rig.Fundamental();
  const double d =
      UndistortedEpipolarDistancePx(*fundamental_, UndistortedPixel(0, left_px), UndistortedPixel(1, right_px));
  ++computed_;
  epipolar_.push_back({left_px, right_px, d});
  return d;
}

Eigen::Vector2d StereoPairMemo::UndistortedPixel(int view, const Eigen::Vector2d& px) {
  for (const Undistorted& u : undistorted_)
    if (u.view == view && Same(u.px, px)) return u.undistorted_px;
  const Eigen::Vector2d out = (view == 0 ? rig_->left : rig_->right).UndistortPixel(px);
  undistorted_.push_back({view, px, out});
  return out;
}

}  // namespace facecap
