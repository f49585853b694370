#include "facecap/tracking/layout_fit.h"

#include <Eigen/Dense>
#include <Eigen/Geometry>
#include <cmath>

#include "facecap/core/error.h"
#include "facecap/tracking/assignment.h"

namespace facecap {
namespace {

// Umeyama 1991: b ~ s R a + t, least squares.
void Similarity(const std::vector<Eigen::Vector3d>& a, const std::vector<Eigen::Vector3d>& b, Eigen::Matrix3d* R,
                Eigen::Vector3d* t, double* s) {
  const int n = static_cast<int>(a.size());
  Eigen::Vector3d ca = Eigen::Vector3d::Zero(), cb = Eigen::Vector3d::Zero();
  for (int i = 0; i < n; ++i) ca += a[i], cb += b[i];
  ca /= n;
  cb /= n;
  Eigen::Matrix3d H = Eigen::Matrix3d::Zero();
  double var_a = 0;
  for (int i = 0; i < n; ++i) {
    H += (b[i] - cb) * (a[i] - ca).transpose();
    var_a += (a[i] - ca).squaredNorm();
  }
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(H, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d D = Eigen::Matrix3d::Identity();
  if ((svd.matrixU() * svd.matrixV().transpose()).determinant() < 0) D(2, 2) = -1;
  *R = svd.matrixU() * D * svd.matrixV().transpose();
  *s = var_a > 0 ? (svd.singularValues().asDiagonal() * D).trace() / var_a : 1.0;
  *t = cb - *s * *R * ca;
}

}  // namespace

void LayoutFitOptions::Check() const {
  if (!(max_rms_mm > 0)) throw Error("layout fit: max_rms_mm must be positive");
  if (!(min_scale > 0 && max_scale > min_scale)) throw Error("layout fit: need 0 < min_scale < max_scale");
  if (iterations < 1) throw Error("layout fit: iterations must be >= 1");
}

namespace {

std::optional<LayoutFit> FitLayout(const MarkerLayout& layout, const std::vector<Eigen::Vector3d>& points,
                                   const LayoutFitOptions& options) {
  const int n = layout.size(), np = static_cast<int>(points.size());
  std::vector<Eigen::Vector3d> canon(n);
  Eigen::Vector3d cc = Eigen::Vector3d::Zero(), cp = Eigen::Vector3d::Zero();
  for (int i = 0; i < n; ++i) canon[i] = layout.markers[i].position_mm, cc += canon[i];
  for (int j = 0; j < np; ++j) cp += points[j];
  cc /= n;
  cp /= np;
  double spread_c = 0, spread_p = 0;
  for (int i = 0; i < n; ++i) spread_c += (canon[i] - cc).squaredNorm();
  for (int j = 0; j < np; ++j) spread_p += (points[j] - cp).squaredNorm();
  if (spread_c <= 0 || spread_p <= 0) return std::nullopt;
  const double s0 = std::sqrt((spread_p / np) / (spread_c / n));

  const Eigen::Matrix3d facing = Eigen::Vector3d(1, -1, -1).asDiagonal();
  std::optional<LayoutFit> best;
  const std::vector<double> gates(n, 1e12);
  for (double yaw : {-40.0, -20.0, 0.0, 20.0, 40.0})
    for (double pitch : {-20.0, 0.0, 20.0})
      for (double roll : {-25.0, 0.0, 25.0}) {
        const double k = M_PI / 180;
        // Rotations of the head in its own (layout) frame: yaw about +Y, pitch about +X, roll about +Z.
        Eigen::Matrix3d R = facing * (Eigen::AngleAxisd(yaw * k, Eigen::Vector3d::UnitY()) *
                                      Eigen::AngleAxisd(pitch * k, Eigen::Vector3d::UnitX()) *
                                      Eigen::AngleAxisd(roll * k, Eigen::Vector3d::UnitZ()))
                                         .toRotationMatrix();
        double s = s0;
        Eigen::Vector3d t = cp - s * R * cc;
        std::vector<int> assign;
        for (int it = 0; it < options.iterations; ++it) {
          Eigen::MatrixXd cost(n, np);
          for (int i = 0; i < n; ++i)
            for (int j = 0; j < np; ++j) cost(i, j) = (s * R * canon[i] + t - points[j]).squaredNorm();
          std::vector<int> next = SolveGatedAssignment(cost, gates);
          std::vector<Eigen::Vector3d> a, b;
          for (int i = 0; i < n; ++i)
            if (next[i] >= 0) a.push_back(canon[i]), b.push_back(points[next[i]]);
          Similarity(a, b, &R, &t, &s);
          if (next == assign) break;
          assign = next;
        }
        if (assign.empty()) continue;
        if (s < options.min_scale || s > options.max_scale) continue;
        double ss = 0;
        for (int i = 0; i < n; ++i)
          if (assign[i] >= 0) ss += (s * R * canon[i] + t - points[assign[i]]).squaredNorm();
        const double rms = std::sqrt(ss / np);
        if (!best || rms < best->rms_mm) {
          best = LayoutFit{assign, R, t, s, rms};
        }
      }
  if (!best || best->rms_mm > options.max_rms_mm) return std::nullopt;
  return best;
}

}  // namespace

std::optional<LayoutFit> FitLayoutToPoints(const MarkerLayout& layout, const std::vector<Eigen::Vector3d>& points,
                                           const LayoutFitOptions& options) {
  options.Check();
  if (static_cast<int>(points.size()) != layout.size())
    throw Error("layout fit: " + std::to_string(points.size()) + " points for a layout of " +
                std::to_string(layout.size()) + " markers");
  return FitLayout(layout, points, options);
}

std::optional<LayoutFit> FitLayoutToSomePoints(const MarkerLayout& layout, const std::vector<Eigen::Vector3d>& points,
                                               const LayoutFitOptions& options) {
  options.Check();
  if (points.size() < 4 || static_cast<int>(points.size()) > layout.size())
    throw Error("layout fit: " + std::to_string(points.size()) + " points for a layout of " +
                std::to_string(layout.size()) + " markers (need 4 to " + std::to_string(layout.size()) + ")");
  return FitLayout(layout, points, options);
}

}  // namespace facecap
