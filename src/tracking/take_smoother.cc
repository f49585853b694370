#include "facecap/tracking/take_smoother.h"

#include <Eigen/Dense>
#include <Eigen/Geometry>
#include <cmath>

#include "facecap/calib/rotation_util.h"
#include "facecap/core/error.h"

namespace facecap {
namespace {

// Value at offset 0 of the least-squares quadratic (linear for 3 samples spanning one side,
// the mean for 2, the sample for 1) through samples (offset, value).
Eigen::Vector3d LocalQuadraticAtZero(const std::vector<double>& offsets, const std::vector<Eigen::Vector3d>& values) {
  const int n = static_cast<int>(offsets.size());
  if (n == 1) return values[0];
  const int degree = n >= 4 ? 2 : 1;
  Eigen::MatrixXd A(n, degree + 1);
  Eigen::MatrixXd B(n, 3);
  for (int k = 0; k < n; ++k) {
    double p = 1;
    for (int d = 0; d <= degree; ++d) A(k, d) = p, p *= offsets[k];
    B.row(k) = values[k].transpose();
  }
  const Eigen::MatrixXd coef = A.colPivHouseholderQr().solve(B);
  return coef.row(0).transpose();
}

}  // namespace

void SmoothTakeZeroPhase(std::vector<TrackedFrame>* frames, int half_window) {
  if (!frames) throw Error("take smoother: no frames");
  if (half_window < 1 || half_window > 15) throw Error("take smoother: half_window must be 1..15");
  std::vector<TrackedFrame>& f = *frames;
  const int n = static_cast<int>(f.size());
  if (n == 0) return;
  const size_t markers = f[0].markers.size();
  for (const TrackedFrame& fr : f)
    if (fr.template_initialised && fr.markers.size() != markers)
      throw Error("take smoother: frame " + std::to_string(fr.index) + " has " + std::to_string(fr.markers.size()) +
                  " markers, the first " + std::to_string(markers));
  // Segments: runs of frames with the same template / neutral state (the head frame is the same).
  std::vector<int> segment(n, 0);
  for (int i = 1; i < n; ++i)
    segment[i] = segment[i - 1] + (f[i].template_initialised != f[i - 1].template_initialised ||
                                   f[i].neutral_ready != f[i - 1].neutral_ready);
  // Raw inputs (the output is written to f).
  std::vector<std::optional<Rigid3d>> pose(n);
  for (int i = 0; i < n; ++i) pose[i] = f[i].camera_from_head;
  std::vector<std::optional<Rigid3d>> smoothed_pose(n);
  for (int i = 0; i < n; ++i) {
    if (!pose[i]) continue;
    std::vector<double> dt;
    std::vector<Eigen::Vector3d> rot, trans;
    // The window, cut at the first frame either side without a pose (the head is not followed
    // across a gap: after a hand over the anchors it may be found elsewhere), kept centred.
    int lo = i, hi = i;
    while (lo - 1 >= std::max(0, i - half_window) && pose[lo - 1] && segment[lo - 1] == segment[i]) --lo;
    while (hi + 1 <= std::min(n - 1, i + half_window) && pose[hi + 1] && segment[hi + 1] == segment[i]) ++hi;
    const int reach = std::min(i - lo, hi - i);
    const int a = i - (lo == i || hi == i ? i - lo : reach), b = i + (lo == i || hi == i ? hi - i : reach);
    for (int k = a; k <= b; ++k) {
      dt.push_back(f[k].time_s - f[i].time_s);
      rot.push_back(calib::LogSo3(pose[i]->R.transpose() * pose[k]->R));
      trans.push_back(pose[k]->t_mm);
    }
    Rigid3d s;
    s.R = pose[i]->R * calib::ExpSo3(LocalQuadraticAtZero(dt, rot));
    s.t_mm = LocalQuadraticAtZero(dt, trans);
    smoothed_pose[i] = s;
  }
  for (size_t m = 0; m < markers; ++m) {
    // Neutral of this marker per segment (constant): point_in_head - divergence where both exist.
    std::vector<std::optional<Eigen::Vector3d>> in_head(n);
    for (int i = 0; i < n; ++i) {
      if (!f[i].template_initialised) continue;
      const TrackedMarker& tm = f[i].markers[m];
      if (tm.status == MarkerStatus::kTracked && tm.point_in_head_mm) in_head[i] = tm.point_in_head_mm;
    }
    for (int i = 0; i < n; ++i) {
      if (!f[i].template_initialised) continue;
      TrackedMarker& tm = f[i].markers[m];
      const std::optional<Eigen::Vector3d> neutral =
          tm.point_in_head_mm && tm.divergence_mm
              ? std::optional<Eigen::Vector3d>(*tm.point_in_head_mm - *tm.divergence_mm)
              : std::nullopt;
      if (in_head[i]) {
        // The window, cut at the first frame either side where the marker was not tracked.
        std::vector<double> dt;
        std::vector<Eigen::Vector3d> values;
        int lo = i, hi = i;
        while (lo - 1 >= std::max(0, i - half_window) && in_head[lo - 1] && segment[lo - 1] == segment[i]) --lo;
        while (hi + 1 <= std::min(n - 1, i + half_window) && in_head[hi + 1] && segment[hi + 1] == segment[i]) ++hi;
        // Keep the window centred (equal reach both sides) so the fit stays zero-phase.
        const int reach = std::min(i - lo, hi - i);
        const int a = i - (lo == i || hi == i ? i - lo : reach), b = i + (lo == i || hi == i ? hi - i : reach);
        for (int k = a; k <= b; ++k) dt.push_back(f[k].time_s - f[i].time_s), values.push_back(*in_head[k]);
        tm.point_in_head_mm = LocalQuadraticAtZero(dt, values);
        if (neutral) tm.divergence_mm = *tm.point_in_head_mm - *neutral;
      }
      if (smoothed_pose[i] && tm.point_in_head_mm && tm.status != MarkerStatus::kLost)
        tm.point_in_left_mm = *smoothed_pose[i] * *tm.point_in_head_mm;
    }
  }
  for (int i = 0; i < n; ++i)
    if (smoothed_pose[i]) f[i].camera_from_head = smoothed_pose[i];
}

}  // namespace facecap
