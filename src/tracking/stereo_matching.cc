#include "facecap/tracking/stereo_matching.h"

#include <cmath>
#include <limits>

#include "facecap/core/error.h"
#include "facecap/tracking/assignment.h"
#include "facecap/tracking/triangulation.h"

namespace facecap {
namespace {

void CheckRig(const StereoRig& rig) {
  if (!rig.left.IsValid() || !rig.right.IsValid())
    throw Error("stereo: the rig's intrinsics are invalid (focal lengths or image size)");
}

}  // namespace

double UndistortedEpipolarDistancePx(const Eigen::Matrix3d& F, const Eigen::Vector2d& l, const Eigen::Vector2d& r) {
  const Eigen::Vector3d lh = l.homogeneous(), rh = r.homogeneous();
  const Eigen::Vector3d line_r = F * lh, line_l = F.transpose() * rh;
  const double e = rh.dot(line_r);
  const double dr = std::abs(e) / line_r.head<2>().norm();
  const double dl = std::abs(e) / line_l.head<2>().norm();
  return std::max(dl, dr);
}

double EpipolarDistancePx(const StereoRig& rig, const Eigen::Vector2d& left_px, const Eigen::Vector2d& right_px) {
  CheckRig(rig);
  return UndistortedEpipolarDistancePx(rig.Fundamental(), rig.left.UndistortPixel(left_px),
                                       rig.right.UndistortPixel(right_px));
}

std::vector<Eigen::Vector2d> EpipolarCurveInRight(const StereoRig& rig, const Eigen::Vector2d& left_px,
                                                  double min_depth_mm, double max_depth_mm, int samples) {
  CheckRig(rig);
  if (!(min_depth_mm > 0 && max_depth_mm > min_depth_mm) || samples < 2)
    throw Error("epipolar curve: need 0 < min_depth_mm < max_depth_mm and at least 2 samples");
  const Eigen::Vector2d n = rig.left.UndistortToNormalised(left_px);
  std::vector<Eigen::Vector2d> out;
  for (int i = 0; i < samples; ++i) {
    // Uniform in inverse depth, so the samples are evenly spread along the line.
    const double inv = 1.0 / min_depth_mm + (1.0 / max_depth_mm - 1.0 / min_depth_mm) * i / (samples - 1);
    const Eigen::Vector3d X = Eigen::Vector3d(n.x(), n.y(), 1.0) / inv;
    if (auto px = rig.right.Project(rig.right_from_left * X)) out.push_back(*px);
  }
  return out;
}

void StereoMatchOptions::Check() const {
  if (!(max_epipolar_px > 0)) throw Error("stereo matching: max_epipolar_px must be positive");
  if (!(min_depth_mm >= 0 && max_depth_mm > min_depth_mm))
    throw Error("stereo matching: need 0 <= min_depth_mm < max_depth_mm");
}

std::vector<std::pair<int, int>> MatchStereoCandidates(const StereoRig& rig,
                                                       const std::vector<Eigen::Vector2d>& left_px,
                                                       const std::vector<Eigen::Vector2d>& right_px,
                                                       const StereoMatchOptions& options) {
  CheckRig(rig);
  options.Check();
  const int nl = static_cast<int>(left_px.size()), nr = static_cast<int>(right_px.size());
  if (nl == 0 || nr == 0) return {};
  const Eigen::Matrix3d F = rig.Fundamental();
  std::vector<Eigen::Vector2d> ul(nl), ur(nr);
  for (int i = 0; i < nl; ++i) ul[i] = rig.left.UndistortPixel(left_px[i]);
  for (int j = 0; j < nr; ++j) ur[j] = rig.right.UndistortPixel(right_px[j]);
  TriangulationOptions tri;
  tri.refine = false;
  tri.min_depth_mm = options.min_depth_mm;
  const double inf = std::numeric_limits<double>::infinity();
  Eigen::MatrixXd cost(nl, nr);
  for (int i = 0; i < nl; ++i)
    for (int j = 0; j < nr; ++j) {
      const double d = UndistortedEpipolarDistancePx(F, ul[i], ur[j]);
      cost(i, j) = inf;
      if (d > options.max_epipolar_px) continue;
      const auto p = TriangulateUndistorted(rig, ul[i], ur[j], tri);
      if (!p || p->point_in_left_mm.z() > options.max_depth_mm) continue;
      cost(i, j) = d;
    }
  std::vector<int> match = SolveGatedAssignment(cost, std::vector<double>(nl, options.max_epipolar_px));
  // Scan order: two matches whose crossed pairs are also admissible lie on a shared epipolar
  // band; keep them in the same left-to-right order in both images.
  for (int pass = 0; pass < nl; ++pass) {
    bool swapped = false;
    for (int a = 0; a < nl; ++a)
      for (int b = a + 1; b < nl; ++b) {
        const int ja = match[a], jb = match[b];
        if (ja < 0 || jb < 0) continue;
        if (!std::isfinite(cost(a, jb)) || !std::isfinite(cost(b, ja))) continue;
        const bool left_order = ul[a].x() < ul[b].x();
        const bool right_order = ur[ja].x() < ur[jb].x();
        if (left_order != right_order) {
          std::swap(match[a], match[b]);
          swapped = true;
        }
      }
    if (!swapped) break;
  }
  std::vector<std::pair<int, int>> out;
  for (int i = 0; i < nl; ++i)
    if (match[i] >= 0) out.emplace_back(i, match[i]);
  return out;
}

}  // namespace facecap
