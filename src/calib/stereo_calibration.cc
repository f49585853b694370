#include "facecap/calib/stereo_calibration.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numeric>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>

#include "facecap/calib/rotation_util.h"
#include "facecap/calib/tsai.h"
#include "facecap/core/error.h"

namespace facecap::calib {
namespace {

using Points2 = std::vector<std::vector<Eigen::Vector2d>>;

cv::Mat KMat(const CameraIntrinsics& k) {
  return (cv::Mat_<double>(3, 3) << k.fx_px, 0, k.cx_px, 0, k.fy_px, k.cy_px, 0, 0, 1);
}
cv::Mat DMat(const CameraIntrinsics& k) {
  return (cv::Mat_<double>(1, 5) << k.dist[0], k.dist[1], k.dist[2], k.dist[3], k.dist[4]);
}
CameraIntrinsics FromCv(const cv::Mat& K, const cv::Mat& D, cv::Size size) {
  CameraIntrinsics c;
  c.width_px = size.width, c.height_px = size.height;
  c.fx_px = K.at<double>(0, 0), c.fy_px = K.at<double>(1, 1), c.cx_px = K.at<double>(0, 2),
  c.cy_px = K.at<double>(1, 2);
  const cv::Mat d = D.reshape(1, 1);
  for (int i = 0; i < 5 && i < static_cast<int>(d.total()); ++i) c.dist[i] = d.at<double>(0, i);
  return c;
}

std::vector<std::vector<cv::Point2f>> ToCv(const Points2& p) {
  std::vector<std::vector<cv::Point2f>> out(p.size());
  for (size_t v = 0; v < p.size(); ++v)
    for (const auto& q : p[v]) out[v].emplace_back(static_cast<float>(q.x()), static_cast<float>(q.y()));
  return out;
}

Rigid3d SolvePose(const CameraIntrinsics& cam, const PlanarTarget& t, const std::vector<Eigen::Vector2d>& px) {
  std::vector<cv::Point3d> obj;
  std::vector<cv::Point2d> img;
  for (size_t i = 0; i < px.size(); ++i) {
    obj.emplace_back(t.points_mm[i].x(), t.points_mm[i].y(), t.points_mm[i].z());
    img.emplace_back(px[i].x(), px[i].y());
  }
  cv::Mat rvec, tvec;
  cv::solvePnP(obj, img, KMat(cam), DMat(cam), rvec, tvec, false, cv::SOLVEPNP_ITERATIVE);
  cv::Mat Rm;
  cv::Rodrigues(rvec, Rm);
  Rigid3d pose;
  cv::cv2eigen(Rm, pose.R);
  cv::cv2eigen(tvec, pose.t_mm);
  return pose;
}

double RmsPx(const CameraIntrinsics& cam, const Rigid3d& pose, const PlanarTarget& t,
             const std::vector<Eigen::Vector2d>& px) {
  double s = 0;
  for (size_t i = 0; i < px.size(); ++i) {
    const auto q = cam.Project(pose * t.points_mm[i]);
    s += q ? (*q - px[i]).squaredNorm() : 1e6;
  }
  return std::sqrt(s / px.size());
}

// Linear triangulation (Hartley & Zisserman 2003, sec. 12.2) from normalised undistorted points.
Eigen::Vector3d Triangulate(const Rigid3d& right_from_left, const Eigen::Vector2d& nl, const Eigen::Vector2d& nr) {
  Eigen::Matrix<double, 3, 4> Pl = Eigen::Matrix<double, 3, 4>::Zero(), Pr;
  Pl.leftCols<3>().setIdentity();
  Pr.leftCols<3>() = right_from_left.R;
  Pr.col(3) = right_from_left.t_mm;
  Eigen::Matrix4d A;
  A.row(0) = nl.x() * Pl.row(2) - Pl.row(0);
  A.row(1) = nl.y() * Pl.row(2) - Pl.row(1);
  A.row(2) = nr.x() * Pr.row(2) - Pr.row(0);
  A.row(3) = nr.y() * Pr.row(2) - Pr.row(1);
  const Eigen::Vector4d X = Eigen::JacobiSVD<Eigen::Matrix4d>(A, Eigen::ComputeFullV).matrixV().col(3);
  return X.head<3>() / X[3];
}

// Rigid (Kabsch) fit of `model` onto `data`; returns per-point distances after the fit.
std::vector<double> RigidFitDistances(const std::vector<Eigen::Vector3d>& model,
                                      const std::vector<Eigen::Vector3d>& data) {
  const int n = static_cast<int>(model.size());
  Eigen::Vector3d mm = Eigen::Vector3d::Zero(), md = Eigen::Vector3d::Zero();
  for (int i = 0; i < n; ++i) mm += model[i], md += data[i];
  mm /= n, md /= n;
  Eigen::Matrix3d S = Eigen::Matrix3d::Zero();
  for (int i = 0; i < n; ++i) S += (data[i] - md) * (model[i] - mm).transpose();
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(S, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d D = Eigen::Matrix3d::Identity();
  if ((svd.matrixU() * svd.matrixV().transpose()).determinant() < 0) D(2, 2) = -1;
  const Eigen::Matrix3d R = svd.matrixU() * D * svd.matrixV().transpose();
  std::vector<double> d;
  for (int i = 0; i < n; ++i) d.push_back((R * (model[i] - mm) + md - data[i]).norm());
  return d;
}

struct Solution {
  StereoRig rig;
  double left_rms = 0, right_rms = 0, stereo_rms = 0;
  Rigid3d tsai_right_from_left;  // Tsai: averaged from both cameras' poses of each view
  bool has_tsai_extrinsics = false;
};

void Report(const ProgressCallback& progress, double fraction, const std::string& stage) {
  if (progress && !progress(fraction, stage)) throw Error("calibration cancelled");
}

Solution Solve(const PlanarTarget& t, cv::Size size, const Points2& left, const Points2& right,
               const StereoCalibrationOptions& o, const ProgressCallback& progress, double f0, double f1) {
  std::vector<std::vector<cv::Point3f>> obj(left.size());
  for (auto& v : obj)
    for (const auto& p : t.points_mm) v.emplace_back(static_cast<float>(p.x()), static_cast<float>(p.y()), 0.0f);
  const auto il = ToCv(left), ir = ToCv(right);
  int flags = 0;
  if (o.fix_k3) flags |= cv::CALIB_FIX_K3;
  if (o.zero_tangential) flags |= cv::CALIB_ZERO_TANGENT_DIST;
  Solution s;
  cv::Mat K1, D1, K2, D2, R, T, E, F;
  int stereo_flags = flags | cv::CALIB_USE_INTRINSIC_GUESS;
  if (o.method == CalibrationMethod::kZhang) {
    std::vector<cv::Mat> rv, tv;
    Report(progress, f0, "calibrating the left camera (Zhang)");
    s.left_rms = cv::calibrateCamera(obj, il, size, K1, D1, rv, tv, flags);
    Report(progress, f0 + 0.3 * (f1 - f0), "calibrating the right camera (Zhang)");
    s.right_rms = cv::calibrateCamera(obj, ir, size, K2, D2, rv, tv, flags);
  } else {
    TsaiSensor sensor = o.tsai_sensor;
    if (sensor.Ncx == 0) {
      sensor.Ncx = sensor.Nfx = size.width;
      sensor.dx_mm = sensor.dy_mm = sensor.dpx_mm = sensor.dpy_mm = 0.0056;
      sensor.cx_px = size.width / 2.0, sensor.cy_px = size.height / 2.0, sensor.sx = 1.0;
    }
    auto tsai_views = [&](const Points2& px) {
      std::vector<std::vector<TsaiPoint>> views(px.size());
      for (size_t v = 0; v < px.size(); ++v)
        for (size_t i = 0; i < px[v].size(); ++i) views[v].push_back({t.points_mm[i], px[v][i]});
      return views;
    };
    Report(progress, f0, "calibrating the left camera (Tsai)");
    const TsaiMultiViewResult tl = CalibrateTsaiMultiView(tsai_views(left), sensor);
    Report(progress, f0 + 0.3 * (f1 - f0), "calibrating the right camera (Tsai)");
    const TsaiMultiViewResult tr = CalibrateTsaiMultiView(tsai_views(right), sensor);
    s.left_rms = tl.summary.rms_px, s.right_rms = tr.summary.rms_px;
    const CameraIntrinsics cl = ToOpenCv(tl.camera, size.width, size.height);
    const CameraIntrinsics cr = ToOpenCv(tr.camera, size.width, size.height);
    K1 = KMat(cl), D1 = DMat(cl), K2 = KMat(cr), D2 = DMat(cr);
    // right_from_left from both Tsai poses of every shared view, averaged.
    std::vector<Eigen::Matrix3d> rots;
    Eigen::Vector3d tsum = Eigen::Vector3d::Zero();
    for (size_t v = 0; v < left.size(); ++v) {
      const Rigid3d rl = tr.camera_from_target[v] * tl.camera_from_target[v].Inverse();
      rots.push_back(rl.R);
      tsum += rl.t_mm;
    }
    const Eigen::Matrix3d Rm = MeanRotation(rots);
    const Eigen::Vector3d tm = tsum / static_cast<double>(left.size());
    s.tsai_right_from_left.R = Rm;
    s.tsai_right_from_left.t_mm = tm;
    s.has_tsai_extrinsics = true;
    // OpenCV 4.6's stereoCalibrate rejects CALIB_USE_EXTRINSIC_GUESS; it starts from the median of
    // its own per-view poses, and the Tsai estimate is kept for the report.
  }
  Report(progress, f0 + 0.6 * (f1 - f0), "stereo refinement");
  s.stereo_rms = cv::stereoCalibrate(obj, il, ir, K1, D1, K2, D2, size, R, T, E, F, stereo_flags,
                                     cv::TermCriteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 100, 1e-10));
  s.rig.left = FromCv(K1, D1, size);
  s.rig.right = FromCv(K2, D2, size);
  cv::cv2eigen(R, s.rig.right_from_left.R);
  cv::cv2eigen(T, s.rig.right_from_left.t_mm);
  if (!s.rig.left.IsValid() || !s.rig.right.IsValid() || !std::isfinite(s.stereo_rms))
    throw Error("stereo calibration failed: the solve returned invalid intrinsics");
  return s;
}

// The mean distance (px) between two detections of the same target points.
double MeanPointDistancePx(const std::vector<Eigen::Vector2d>& a, const std::vector<Eigen::Vector2d>& b) {
  double sum = 0;
  for (size_t i = 0; i < a.size(); ++i) sum += (a[i] - b[i]).norm();
  return a.empty() ? 0 : sum / a.size();
}

// "; rejected: A (reason), B (reason)" for the error message.
std::string RejectedList(const std::vector<ViewReport>& views) {
  std::string out;
  int n = 0;
  for (const ViewReport& v : views) {
    if (v.used) continue;
    if (n++ == 6) {
      out += ", ...";
      break;
    }
    out += (out.empty() ? "; rejected: " : ", ") + v.name + " (" + v.reason + ")";
  }
  return out;
}

// A view whose target sits where an earlier view's does, in both cameras (within 1 px on average),
// adds no constraint but weights the solve towards one pose: it is rejected, naming the earlier view.
void RejectRepeatedViews(Points2* left, Points2* right, std::vector<int>* used_index, std::vector<ViewReport>* views) {
  constexpr double kSamePosePx = 1.0;
  Points2 kept_left, kept_right;
  std::vector<int> kept_index;
  for (size_t k = 0; k < left->size(); ++k) {
    int same_as = -1;
    double apart = 0;
    for (size_t j = 0; j < kept_left.size() && same_as < 0; ++j) {
      const double dl = MeanPointDistancePx((*left)[k], kept_left[j]);
      const double dr = MeanPointDistancePx((*right)[k], kept_right[j]);
      if (dl < kSamePosePx && dr < kSamePosePx) same_as = kept_index[j], apart = std::max(dl, dr);
    }
    if (same_as >= 0) {
      ViewReport& r = (*views)[(*used_index)[k]];
      r.used = false;
      char buf[64];
      std::snprintf(buf, sizeof buf, "%.2f", apart);
      r.reason = "the same target pose as " + (*views)[same_as].name + " (" + buf +
                 " px apart); move and tilt the target between views";
      continue;
    }
    kept_left.push_back((*left)[k]);
    kept_right.push_back((*right)[k]);
    kept_index.push_back((*used_index)[k]);
  }
  *left = std::move(kept_left);
  *right = std::move(kept_right);
  *used_index = std::move(kept_index);
}

// Planar calibration is degenerate when every view's target plane is parallel (Zhang 2000,
// sec. 3.3): the focal length and the baseline become unobservable, yet the solve reports a tiny
// RMS. Each view's plane normal is estimated with a rough camera (focal = the image's long side,
// centred principal point); the views must differ in tilt by at least kMinTiltDeg.
void CheckViewsDifferInTilt(const PlanarTarget& t, cv::Size size, const Points2& left,
                            const std::vector<int>& used_index, const std::vector<ViewReport>& views) {
  constexpr double kMinTiltDeg = 4.0;
  if (left.size() < 2) return;
  const double f = std::max(size.width, size.height);
  const cv::Matx33d K(f, 0, 0.5 * size.width, 0, f, 0.5 * size.height, 0, 0, 1);
  std::vector<cv::Point3f> object;
  for (const auto& p : t.points_mm) object.emplace_back(p.x(), p.y(), p.z());
  std::vector<Eigen::Vector3d> normals;
  for (const auto& view : left) {
    std::vector<cv::Point2f> image;
    for (const auto& p : view) image.emplace_back(static_cast<float>(p.x()), static_cast<float>(p.y()));
    cv::Vec3d rvec, tvec;
    if (!cv::solvePnP(object, image, K, cv::noArray(), rvec, tvec, false, cv::SOLVEPNP_IPPE)) return;
    cv::Matx33d R;
    cv::Rodrigues(rvec, R);
    normals.emplace_back(R(0, 2), R(1, 2), R(2, 2));
  }
  double widest = 0;
  size_t a = 0, b = 1;
  for (size_t i = 0; i < normals.size(); ++i)
    for (size_t j = i + 1; j < normals.size(); ++j) {
      const double angle = std::acos(std::clamp(normals[i].dot(normals[j]), -1.0, 1.0)) * 180.0 / M_PI;
      if (angle > widest) widest = angle, a = i, b = j;
    }
  if (widest >= kMinTiltDeg) return;
  char buf[160];
  std::snprintf(buf, sizeof buf, "%.1f deg (between %s and %s)", widest, views[used_index[a]].name.c_str(),
                views[used_index[b]].name.c_str());
  throw Error("calibration: the target is tilted alike in all " + std::to_string(normals.size()) +
              " views: its plane turns by at most " + buf + "; planar calibration needs views tilted by " +
              "at least " + std::to_string(static_cast<int>(kMinTiltDeg)) +
              " deg apart (tilt the target 10-30 deg to different sides between views)");
}

}  // namespace

CalibrationMethod ParseCalibrationMethod(const std::string& name) {
  if (name == "zhang") return CalibrationMethod::kZhang;
  if (name == "tsai") return CalibrationMethod::kTsai;
  throw Error("--method: '" + name + "' is not tsai or zhang");
}

std::string MethodName(CalibrationMethod m) { return m == CalibrationMethod::kZhang ? "zhang" : "tsai"; }

void StereoCalibrationOptions::Check() const {
  if (min_views < 2) throw Error("StereoCalibrationOptions: min_views must be >= 2");
  if (tsai_sensor.Ncx != 0) tsai_sensor.Check();
}

Eigen::Vector2d ImagedCircleCentroid(const CameraIntrinsics& cam, const Rigid3d& pose, const Eigen::Vector3d& c,
                                     double radius) {
  // Area centroid of the projected boundary polygon (shoelace formula), 96 vertices.
  const int n = 96;
  std::vector<Eigen::Vector2d> poly;
  for (int k = 0; k < n; ++k) {
    const double a = 2 * M_PI * k / n;
    const auto q = cam.Project(pose * (c + radius * Eigen::Vector3d(std::cos(a), std::sin(a), 0)));
    if (!q) return *cam.Project(pose * c);
    poly.push_back(*q);
  }
  double area = 0;
  Eigen::Vector2d acc = Eigen::Vector2d::Zero();
  for (int k = 0; k < n; ++k) {
    const Eigen::Vector2d& p = poly[k];
    const Eigen::Vector2d& q = poly[(k + 1) % n];
    const double cross = p.x() * q.y() - q.x() * p.y();
    area += cross;
    acc += cross * (p + q);
  }
  return acc / (3 * area);
}

std::vector<double> TargetTriangulationErrors(const StereoRig& rig, const PlanarTarget& t, const Points2& left,
                                              const Points2& right) {
  if (left.size() != right.size()) throw Error("TargetTriangulationErrors: left and right view counts differ");
  std::vector<double> all;
  for (size_t v = 0; v < left.size(); ++v) {
    if (left[v].size() != t.points_mm.size() || right[v].size() != t.points_mm.size())
      throw Error("TargetTriangulationErrors: view " + std::to_string(v) + " does not have one point per target point");
    std::vector<Eigen::Vector3d> tri;
    for (size_t i = 0; i < left[v].size(); ++i)
      tri.push_back(Triangulate(rig.right_from_left, rig.left.UndistortToNormalised(left[v][i]),
                                rig.right.UndistortToNormalised(right[v][i])));
    const auto d = RigidFitDistances(t.points_mm, tri);
    all.insert(all.end(), d.begin(), d.end());
  }
  return all;
}

double EpipolarRmsPx(const StereoRig& rig, const Points2& left, const Points2& right) {
  if (left.size() != right.size()) throw Error("EpipolarRmsPx: left and right view counts differ");
  const Eigen::Matrix3d F = rig.Fundamental();
  double s = 0;
  int n = 0;
  for (size_t v = 0; v < left.size(); ++v) {
    if (left[v].size() != right[v].size())
      throw Error("EpipolarRmsPx: view " + std::to_string(v) + " point counts differ");
    for (size_t i = 0; i < left[v].size(); ++i) {
      const Eigen::Vector3d xl = rig.left.UndistortPixel(left[v][i]).homogeneous();
      const Eigen::Vector3d xr = rig.right.UndistortPixel(right[v][i]).homogeneous();
      const Eigen::Vector3d lr = F * xl, ll = F.transpose() * xr;
      const double e = xr.dot(lr);
      s += 0.5 * (e * e / lr.head<2>().squaredNorm() + e * e / ll.head<2>().squaredNorm());
      ++n;
    }
  }
  return n ? std::sqrt(s / n) : 0;
}

StereoCalibrationResult CalibrateStereo(const std::vector<StereoObservation>& obs, const PlanarTarget& t, cv::Size size,
                                        const StereoCalibrationOptions& o, const ProgressCallback& progress) {
  o.Check();
  if (size.width <= 0 || size.height <= 0) throw Error("CalibrateStereo: image size must be positive");
  StereoCalibrationResult result;
  Points2 left, right;
  std::vector<int> used_index;
  for (size_t v = 0; v < obs.size(); ++v) {
    ViewReport r;
    r.name = obs[v].name.empty() ? "view " + std::to_string(v) : obs[v].name;
    const auto& L = obs[v].left;
    const auto& R = obs[v].right;
    if (!L.found)
      r.reason = "left: " + L.reason;
    else if (!R.found)
      r.reason = "right: " + R.reason;
    else if (L.image_points_px.size() != t.points_mm.size() || R.image_points_px.size() != t.points_mm.size())
      r.reason = "detection does not have one point per target point";
    else {
      r.used = true;
      left.push_back(L.image_points_px);
      right.push_back(R.image_points_px);
      used_index.push_back(static_cast<int>(v));
    }
    result.views.push_back(r);
  }
  const size_t seen_by_both = left.size();
  RejectRepeatedViews(&left, &right, &used_index, &result.views);
  if (static_cast<int>(left.size()) < o.min_views)
    throw Error("calibration needs at least " + std::to_string(o.min_views) + " views seen by both cameras" +
                (seen_by_both > left.size() ? " in different poses" : "") + ", got " + std::to_string(left.size()) +
                " of " + std::to_string(obs.size()) + (obs.size() > left.size() ? RejectedList(result.views) : ""));
  CheckViewsDifferInTilt(t, size, left, used_index, result.views);

  Solution s = Solve(t, size, left, right, o, progress, 0.0, 0.5);
  const bool circles = t.kind != TargetKind::kChessboard && t.radii_mm.size() == t.points_mm.size();
  std::vector<Rigid3d> poses;
  if (circles && o.correct_circle_bias) {
    Report(progress, 0.5, "removing the ellipse-centre bias");
    for (size_t v = 0; v < left.size(); ++v) {
      const Rigid3d lp = SolvePose(s.rig.left, t, left[v]);
      const Rigid3d rp = s.rig.right_from_left * lp;
      for (size_t i = 0; i < t.points_mm.size(); ++i) {
        const Eigen::Vector3d& c = t.points_mm[i];
        left[v][i] -= ImagedCircleCentroid(s.rig.left, lp, c, t.radii_mm[i]) - *s.rig.left.Project(lp * c);
        right[v][i] -= ImagedCircleCentroid(s.rig.right, rp, c, t.radii_mm[i]) - *s.rig.right.Project(rp * c);
      }
    }
    s = Solve(t, size, left, right, o, progress, 0.5, 0.9);
  }
  Report(progress, 0.9, "measuring errors");
  RigFile& rf = result.rig;
  rf.rig = s.rig;
  rf.method = MethodName(o.method);
  rf.date = UtcTimestamp();
  rf.target = t.spec;
  rf.errors.left_rms_px = s.left_rms;
  rf.errors.right_rms_px = s.right_rms;
  rf.errors.stereo_rms_px = s.stereo_rms;
  rf.errors.epipolar_rms_px = EpipolarRmsPx(s.rig, left, right);
  const std::vector<double> err = TargetTriangulationErrors(s.rig, t, left, right);
  const double mean = std::accumulate(err.begin(), err.end(), 0.0) / err.size();
  double var = 0;
  for (double e : err) var += (e - mean) * (e - mean);
  rf.errors.target_error_mean_mm = mean;
  rf.errors.target_error_std_mm = std::sqrt(var / err.size());
  rf.errors.views_used = static_cast<int>(left.size());
  rf.errors.views_rejected = static_cast<int>(obs.size() - left.size());
  const size_t np = t.points_mm.size();
  for (size_t k = 0; k < used_index.size(); ++k) {
    ViewReport& r = result.views[used_index[k]];
    const Rigid3d lp = SolvePose(s.rig.left, t, left[k]);
    result.left_from_target.push_back(lp);
    r.left_rms_px = RmsPx(s.rig.left, lp, t, left[k]);
    r.right_rms_px = RmsPx(s.rig.right, s.rig.right_from_left * lp, t, right[k]);
    r.epipolar_rms_px = EpipolarRmsPx(s.rig, {left[k]}, {right[k]});
    r.target_error_mean_mm = std::accumulate(err.begin() + k * np, err.begin() + (k + 1) * np, 0.0) / np;
  }
  result.summary.converged = true;
  result.summary.rms_px = s.stereo_rms;
  result.summary.message =
      "stereo RMS " + std::to_string(s.stereo_rms) + " px over " + std::to_string(left.size()) + " views";
  if (s.has_tsai_extrinsics) {
    result.summary.message +=
        "; Tsai pose-averaged right_from_left differs from the refined one by " +
        std::to_string((s.tsai_right_from_left.t_mm - s.rig.right_from_left.t_mm).norm()) + " mm, " +
        std::to_string(RotationAngleBetween(s.tsai_right_from_left.R, s.rig.right_from_left.R) * 180 / M_PI) + " deg";
  }
  Report(progress, 1.0, "done");
  return result;
}

StereoCalibrationResult CalibrateStereoImages(const std::vector<cv::Mat>& L, const std::vector<cv::Mat>& R,
                                              const PlanarTarget& t, const StereoCalibrationOptions& o,
                                              const std::vector<std::string>& names, const ProgressCallback& progress) {
  if (L.size() != R.size())
    throw Error("calibration: " + std::to_string(L.size()) + " left images but " + std::to_string(R.size()) +
                " right images");
  if (L.empty()) throw Error("calibration: no images");
  const cv::Size size = L[0].size();
  std::vector<StereoObservation> obs;
  for (size_t i = 0; i < L.size(); ++i) {
    const std::string name = i < names.size() ? names[i] : "pair " + std::to_string(i);
    if (L[i].size() != size || R[i].size() != size)
      throw Error("calibration: " + name + " has a different image size from the first pair");
    Report(progress, 0.3 * i / L.size(), "detecting the target in " + name);
    obs.push_back({name, DetectTarget(L[i], t), DetectTarget(R[i], t)});
  }
  // The solve's own progress is mapped into [0.3, 1].
  ProgressCallback inner;
  if (progress) inner = [&](double f, const std::string& s) { return progress(0.3 + 0.7 * f, s); };
  return CalibrateStereo(obs, t, size, o, inner);
}

}  // namespace facecap::calib
