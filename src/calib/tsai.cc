#include "facecap/calib/tsai.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <fstream>
#include <iomanip>
#include <opencv2/calib3d.hpp>
#include <optional>
#include <sstream>

#include "facecap/calib/rotation_util.h"
#include "facecap/core/error.h"
#include "facecap/core/file_io.h"

namespace facecap::calib {
namespace {

constexpr double kDeg = M_PI / 180.0;

// Singular values of the centred point cloud (descending), for degeneracy tests.
template <int D>
Eigen::Matrix<double, D, 1> SpreadSingularValues(const std::vector<Eigen::Matrix<double, D, 1>>& p) {
  Eigen::Matrix<double, D, 1> mean = Eigen::Matrix<double, D, 1>::Zero();
  for (const auto& q : p) mean += q;
  mean /= static_cast<double>(p.size());
  Eigen::Matrix<double, Eigen::Dynamic, D> A(p.size(), D);
  for (size_t i = 0; i < p.size(); ++i) A.row(i) = (p[i] - mean).transpose();
  return Eigen::JacobiSVD<Eigen::Matrix<double, Eigen::Dynamic, D>>(A).singularValues();
}

Eigen::Matrix3d NearestRotation(const Eigen::Matrix3d& M) {
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(M, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d R = svd.matrixU() * svd.matrixV().transpose();
  if (R.determinant() < 0) {
    Eigen::Matrix3d U = svd.matrixU();
    U.col(2) *= -1;
    R = U * svd.matrixV().transpose();
  }
  return R;
}

// Stage 4 / multi-view parameter packing helpers.
struct PoseParams {
  Eigen::Matrix3d R0;
  Eigen::Matrix3d R(const Eigen::Vector3d& w) const { return ExpSo3(w) * R0; }
};

}  // namespace

std::vector<TsaiPoint> LoadTsaiPoints(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw Error(path + ": cannot open point file");
  std::vector<TsaiPoint> points;
  std::string line;
  int line_no = 0;
  while (std::getline(in, line)) {
    ++line_no;
    const size_t hash = line.find('#');
    if (hash != std::string::npos) line = line.substr(0, hash);
    std::istringstream ss(line);
    std::vector<double> v;
    std::string tok;
    while (ss >> tok) {
      size_t used = 0;
      double d = 0;
      try {
        d = std::stod(tok, &used);
      } catch (...) {
        used = 0;
      }
      if (used == 0 || used != tok.size() || !std::isfinite(d))
        throw Error(path + ":" + std::to_string(line_no) + ": '" + tok + "' is not a number");
      v.push_back(d);
    }
    if (v.empty()) continue;
    if (v.size() != 5)
      throw Error(path + ":" + std::to_string(line_no) + ": expected 5 numbers 'xw yw zw Xf Yf', got " +
                  std::to_string(v.size()));
    points.push_back({Eigen::Vector3d(v[0], v[1], v[2]), Eigen::Vector2d(v[3], v[4])});
  }
  if (points.empty()) throw Error(path + ": no points (expected lines 'xw yw zw Xf Yf')");
  return points;
}

void SaveTsaiPoints(const std::string& path, const std::vector<TsaiPoint>& points) {
  std::ostringstream out;
  out << "# xw_mm yw_mm zw_mm Xf_px Yf_px\n" << std::setprecision(10);
  for (const auto& p : points)
    out << p.world_mm.x() << ' ' << p.world_mm.y() << ' ' << p.world_mm.z() << ' ' << p.image_px.x() << ' '
        << p.image_px.y() << '\n';
  WriteFileAtomically(path, out.str());
}

void TsaiOptions::Check() const {
  if (!(min_tilt_deg >= 0 && min_tilt_deg < 80)) throw Error("TsaiOptions: min_tilt_deg must be in [0, 80)");
  LmOptions unbounded = lm;  // the stages set their own bounds
  unbounded.lower.resize(0), unbounded.upper.resize(0), unbounded.typical.resize(0);
  std::string why;
  if (!unbounded.IsValid(0, &why)) throw Error("TsaiOptions: " + why);
}

double TsaiRmsPx(const TsaiCamera& camera, const std::vector<TsaiPoint>& points) {
  if (points.empty()) return 0;
  double sum = 0;
  for (const auto& p : points) {
    const auto q = camera.Project(p.world_mm);
    sum += q ? (*q - p.image_px).squaredNorm() : 1e6;
  }
  return std::sqrt(sum / points.size());
}

TsaiResult CalibrateTsai(const std::vector<TsaiPoint>& points, const TsaiSensor& sensor, const TsaiOptions& options) {
  options.Check();
  sensor.Check();
  const int n = static_cast<int>(points.size());
  bool all_z0 = true;
  double world_scale = 0;
  for (const auto& p : points) {
    if (!p.world_mm.allFinite() || !p.image_px.allFinite()) throw Error("Tsai: a point has a non-finite coordinate");
    world_scale = std::max(world_scale, p.world_mm.cwiseAbs().maxCoeff());
  }
  for (const auto& p : points) all_z0 &= std::abs(p.world_mm.z()) <= 1e-9 * std::max(1.0, world_scale);
  bool coplanar = options.variant == TsaiVariant::kCoplanar || (options.variant == TsaiVariant::kAuto && all_z0);
  const int min_points = coplanar ? 5 : 7;
  if (n < min_points)
    throw Error("Tsai: " + std::string(coplanar ? "coplanar" : "non-coplanar") + " calibration needs at least " +
                std::to_string(min_points) + " points, got " + std::to_string(n));
  if (coplanar && !all_z0) throw Error("Tsai: coplanar calibration needs zw = 0 for every point");

  // Degeneracy of the point sets.
  std::vector<Eigen::Vector3d> world;
  std::vector<Eigen::Vector2d> image;
  for (const auto& p : points) {
    world.push_back(p.world_mm);
    image.push_back(p.image_px);
  }
  const Eigen::Vector3d sw = SpreadSingularValues<3>(world);
  const Eigen::Vector2d si = SpreadSingularValues<2>(image);
  if (sw[0] <= 0 || sw[1] < 1e-6 * sw[0]) throw Error("Tsai: the world points are collinear (or all equal)");
  if (si[0] <= 0 || si[1] < 1e-6 * si[0]) throw Error("Tsai: the image points are collinear (target seen edge-on?)");
  if (!coplanar && sw[2] < 1e-6 * sw[0])
    throw Error("Tsai: non-coplanar calibration on coplanar world points; use the coplanar variant (zw = 0)");

  TsaiCamera cam;
  cam.sensor = sensor;
  cam.cx_px = sensor.cx_px;
  cam.cy_px = sensor.cy_px;
  cam.sx = sensor.sx;

  // Normalise the world points: p' = (p - c) / s (for coplanar keep z = 0).
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  for (const auto& p : world) centre += p;
  centre /= n;
  if (coplanar) centre.z() = 0;
  double scale = 0;
  for (const auto& p : world) scale += (p - centre).norm();
  scale /= n;

  // Distorted sensor coordinates with the a-priori centre (and sx = 1 for non-coplanar, eq. 17).
  std::vector<Eigen::Vector2d> d(n);
  for (int i = 0; i < n; ++i) {
    d[i] = Eigen::Vector2d(sensor.dpx_mm * (image[i].x() - cam.cx_px) / (coplanar ? cam.sx : 1.0),
                           sensor.dpy_mm * (image[i].y() - cam.cy_px));
  }

  // Stage 1: radial alignment constraint, Xd * y = Yd * x, homogeneous least squares.
  Eigen::Matrix3d R;
  Eigen::Vector3d T_norm;  // translation for the normalised world points
  if (coplanar) {
    Eigen::MatrixXd A(n, 6);
    for (int i = 0; i < n; ++i) {
      const Eigen::Vector3d q = (world[i] - centre) / scale;
      A.row(i) << d[i].y() * q.x(), d[i].y() * q.y(), d[i].y(), -d[i].x() * q.x(), -d[i].x() * q.y(), -d[i].x();
    }
    Eigen::JacobiSVD<Eigen::MatrixXd> svd(A, Eigen::ComputeFullV);
    const Eigen::VectorXd& s = svd.singularValues();
    if (s[4] < 1e-10 * s[0]) throw Error("Tsai: the coplanar linear stage is rank deficient (degenerate point layout)");
    Eigen::VectorXd v = svd.matrixV().col(5);  // (r1 r2 Tx r4 r5 Ty) up to scale
    // Scale from the orthonormality of the 2x2 block (Tsai eq. 11 in homogeneous form).
    const double r1 = v[0], r2 = v[1], r4 = v[3], r5 = v[4];
    const double Sr = r1 * r1 + r2 * r2 + r4 * r4 + r5 * r5;
    const double det = r1 * r5 - r4 * r2;
    double inv_lambda2;
    if (std::abs(det) > 1e-12 * Sr) {
      inv_lambda2 = (Sr - std::sqrt(std::max(0.0, Sr * Sr - 4 * det * det))) / (2 * det * det);
    } else {
      // One row or column of the block vanishes: the remaining pair has unit norm (Tsai 1987).
      const double rows = std::max(r1 * r1 + r2 * r2, r4 * r4 + r5 * r5);
      const double cols = std::max(r1 * r1 + r4 * r4, r2 * r2 + r5 * r5);
      inv_lambda2 = 1.0 / std::max(rows, cols);
    }
    v *= std::sqrt(inv_lambda2);
    // Sign: the camera-frame x, y of each point must share the signs of Xd, Yd.
    double agree = 0;
    for (int i = 0; i < n; ++i) {
      const Eigen::Vector3d q = (world[i] - centre) / scale;
      const double x = v[0] * q.x() + v[1] * q.y() + v[2];
      const double y = v[3] * q.x() + v[4] * q.y() + v[5];
      agree += x * d[i].x() + y * d[i].y();
    }
    if (agree < 0) v = -v;
    const double a1 = v[0], a2 = v[1], a4 = v[3], a5 = v[4];
    double r3 = std::sqrt(std::max(0.0, 1 - a1 * a1 - a2 * a2));
    double r6 = std::sqrt(std::max(0.0, 1 - a4 * a4 - a5 * a5));
    if (a1 * a4 + a2 * a5 > 0) r6 = -r6;  // rows 1 and 2 orthogonal
    auto build = [&](double s3) {
      Eigen::Matrix3d M;
      M.row(0) << a1, a2, s3 * r3;
      M.row(1) << a4, a5, s3 * r6;
      M.row(2) = M.row(0).cross(M.row(1));
      return NearestRotation(M);
    };
    T_norm = Eigen::Vector3d(v[2], v[5], 0);
    // Stage 2 for both signs of r3 (Tsai: if f < 0, flip r3, r6, r7, r8); keep the one with f > 0.
    R = build(1.0);
    auto f_sign = [&](const Eigen::Matrix3d& Rc) {
      Eigen::MatrixXd B(n, 2);
      Eigen::VectorXd b(n);
      for (int i = 0; i < n; ++i) {
        const Eigen::Vector3d q = (world[i] - centre) / scale;
        const double y = Rc.row(1).dot(q) + T_norm.y();
        const double w = Rc.row(2).dot(q);
        B.row(i) << y, -d[i].y();
        b[i] = w * d[i].y();
      }
      return Eigen::Vector2d(B.colPivHouseholderQr().solve(b));
    };
    if (f_sign(R)[0] < 0) R = build(-1.0);
    const double tilt_deg = std::acos(std::min(1.0, std::abs(R(2, 2)))) / kDeg;
    if (tilt_deg < options.min_tilt_deg) {
      std::ostringstream m;
      m << "Tsai: the coplanar target is nearly parallel to the image plane (tilt " << std::fixed
        << std::setprecision(1) << tilt_deg << " deg < " << options.min_tilt_deg
        << " deg): f and Tz cannot be separated";
      throw Error(m.str());
    }
  } else {
    Eigen::MatrixXd A(n, 8);
    for (int i = 0; i < n; ++i) {
      const Eigen::Vector3d q = (world[i] - centre) / scale;
      A.row(i) << d[i].y() * q.x(), d[i].y() * q.y(), d[i].y() * q.z(), d[i].y(), -d[i].x() * q.x(), -d[i].x() * q.y(),
          -d[i].x() * q.z(), -d[i].x();
    }
    Eigen::JacobiSVD<Eigen::MatrixXd> svd(A, Eigen::ComputeFullV);
    const Eigen::VectorXd& s = svd.singularValues();
    if (s[6] < 1e-10 * s[0])
      throw Error("Tsai: the non-coplanar linear stage is rank deficient (degenerate point layout)");
    Eigen::VectorXd v = svd.matrixV().col(7);  // (sx r1, sx r2, sx r3, sx Tx, r4, r5, r6, Ty)
    v /= v.segment<3>(4).norm();               // |row 2| = 1
    double agree = 0;
    for (int i = 0; i < n; ++i) {
      const Eigen::Vector3d q = (world[i] - centre) / scale;
      agree += (v.head<3>().dot(q) + v[3]) * d[i].x() + (v.segment<3>(4).dot(q) + v[7]) * d[i].y();
    }
    if (agree < 0) v = -v;
    cam.sx = v.head<3>().norm();  // eq. 17 and following: sx = |Ty| * |(a1, a2, a3)|
    Eigen::Matrix3d M;
    M.row(0) = v.head<3>().transpose() / cam.sx;
    M.row(1) = v.segment<3>(4).transpose();
    M.row(2) = M.row(0).cross(M.row(1));
    R = NearestRotation(M);
    T_norm = Eigen::Vector3d(v[3] / cam.sx, v[7], 0);
    for (int i = 0; i < n; ++i) d[i].x() /= cam.sx;  // Xd with the estimated sx
  }

  // Stage 2: f and Tz from y_i f - Yd_i Tz = w_i Yd_i (eq. 15), normalised units.
  {
    Eigen::MatrixXd B(n, 2);
    Eigen::VectorXd b(n);
    for (int i = 0; i < n; ++i) {
      const Eigen::Vector3d q = (world[i] - centre) / scale;
      const double y = R.row(1).dot(q) + T_norm.y();
      const double w = R.row(2).dot(q);
      B.row(i) << y, -d[i].y();
      b[i] = w * d[i].y();
    }
    Eigen::JacobiSVD<Eigen::MatrixXd> svd(B, Eigen::ComputeThinU | Eigen::ComputeThinV);
    if (svd.singularValues()[1] < 1e-9 * svd.singularValues()[0])
      throw Error("Tsai: f and Tz cannot be separated (the target shows no depth variation)");
    const Eigen::Vector2d ft = svd.solve(b);
    cam.f_mm = ft[0];
    T_norm.z() = ft[1];
  }
  if (!(cam.f_mm > 0) || !(T_norm.z() > 0))
    throw Error(
        "Tsai: the closed-form stage gives f <= 0 or Tz <= 0 (mirrored/left-handed world points or wrong sensor "
        "constants?)");
  // Back to millimetres: p_cam = R p + T with T = s T' - R c.
  cam.camera_from_world.R = R;
  cam.camera_from_world.t_mm = scale * T_norm - R * centre;
  cam.kappa1_per_mm2 = 0;

  TsaiResult result;
  result.coplanar = coplanar;

  // Stage 3: f, Tz, kappa1 on the exact model, Xd, Yd -> Xu, Yu (eq. 16), R, Tx, Ty fixed.
  {
    const Eigen::Matrix3d Rw = cam.camera_from_world.R;
    const Eigen::Vector3d Tw = cam.camera_from_world.t_mm;
    auto residual = [&](const Eigen::VectorXd& x, Eigen::VectorXd* r) {
      r->resize(2 * n);
      for (int i = 0; i < n; ++i) {
        Eigen::Vector3d p = Rw * world[i] + Tw;
        p.z() = p.z() - Tw.z() + x[1];
        const double k = 1 + x[2] * d[i].squaredNorm();
        (*r)[2 * i] = (d[i].x() * k - x[0] * p.x() / p.z()) / sensor.dpx_mm;
        (*r)[2 * i + 1] = (d[i].y() * k - x[0] * p.y() / p.z()) / sensor.dpy_mm;
      }
    };
    Eigen::VectorXd x(3);
    x << cam.f_mm, Tw.z(), 0.0;
    LmOptions lm = options.lm;
    lm.lower = Eigen::Vector3d(1e-6, 1e-6, -1.0);
    lm.upper = Eigen::Vector3d(1e6, 1e9, 1.0);
    lm.typical = Eigen::Vector3d(1.0, 100.0, 1e-3);
    result.stage3 = SolveLeastSquares(residual, &x, lm);
    cam.f_mm = x[0];
    cam.camera_from_world.t_mm.z() = x[1];
    cam.kappa1_per_mm2 = x[2];
  }

  // Stage 4: full optimisation of distorted-pixel reprojection error.
  {
    const bool free_sx = !coplanar && options.optimise_sx;
    const bool free_c = options.optimise_centre;
    const int np = 8 + (free_c ? 2 : 0) + (free_sx ? 1 : 0);
    const PoseParams pose{cam.camera_from_world.R};
    auto unpack = [&](const Eigen::VectorXd& x) {
      TsaiCamera c = cam;
      c.camera_from_world.R = pose.R(x.head<3>());
      c.camera_from_world.t_mm = x.segment<3>(3);
      c.f_mm = x[6];
      c.kappa1_per_mm2 = x[7];
      int k = 8;
      if (free_c) {
        c.cx_px = x[k++];
        c.cy_px = x[k++];
      }
      if (free_sx) c.sx = x[k++];
      return c;
    };
    auto residual = [&](const Eigen::VectorXd& x, Eigen::VectorXd* r) {
      const TsaiCamera c = unpack(x);
      r->resize(2 * n);
      for (int i = 0; i < n; ++i) {
        const auto q = c.Project(world[i]);
        if (q)
          r->segment<2>(2 * i) = *q - image[i];
        else
          r->segment<2>(2 * i).setConstant(1e3);
      }
    };
    Eigen::VectorXd x(np), lo(np), hi(np), typ(np);
    x.head<3>().setZero();
    x.segment<3>(3) = cam.camera_from_world.t_mm;
    x[6] = cam.f_mm;
    x[7] = cam.kappa1_per_mm2;
    lo.head<6>().setConstant(-1e9);
    hi.head<6>().setConstant(1e9);
    lo.head<3>().setConstant(-M_PI);
    hi.head<3>().setConstant(M_PI);
    lo[5] = 1e-6;
    lo[6] = 1e-6, hi[6] = 1e6;
    lo[7] = -1, hi[7] = 1;
    typ << 1, 1, 1, 100, 100, 100, 1, 1e-3, Eigen::VectorXd::Constant(np - 8, 1.0);
    int k = 8;
    if (free_c) {
      x[k] = cam.cx_px, lo[k] = -1e5, hi[k] = 1e5, typ[k] = 100, ++k;
      x[k] = cam.cy_px, lo[k] = -1e5, hi[k] = 1e5, typ[k] = 100, ++k;
    }
    if (free_sx) x[k] = cam.sx, lo[k] = 0.5, hi[k] = 2.0, typ[k] = 1, ++k;
    LmOptions lm = options.lm;
    lm.lower = lo;
    lm.upper = hi;
    lm.typical = typ;
    result.summary = SolveLeastSquares(residual, &x, lm);
    cam = unpack(x);
  }
  result.camera = cam;
  result.summary.rms_px = TsaiRmsPx(cam, points);
  result.stage3.rms_px = result.summary.rms_px;
  return result;
}

TsaiMultiViewResult CalibrateTsaiMultiView(const std::vector<std::vector<TsaiPoint>>& views, const TsaiSensor& sensor,
                                           const TsaiOptions& options, const IterationCallback& callback) {
  if (views.empty()) throw Error("Tsai multi-view: no views");
  TsaiOptions single = options;
  single.variant = TsaiVariant::kCoplanar;
  single.optimise_centre = false;  // one plane fixes the centre poorly: share it across views
  // Start: single-view coplanar Tsai where the view allows it (not too close to fronto-parallel);
  // the other views get their pose from the median intrinsics by PnP.
  std::vector<std::optional<TsaiResult>> starts(views.size());
  std::vector<double> fs, ks;
  std::string first_error;
  for (size_t v = 0; v < views.size(); ++v) {
    try {
      starts[v] = CalibrateTsai(views[v], sensor, single);
      fs.push_back(starts[v]->camera.f_mm);
      ks.push_back(starts[v]->camera.kappa1_per_mm2);
    } catch (const Error& e) {
      if (views[v].size() < 4) throw Error("Tsai multi-view: view " + std::to_string(v) + ": " + e.what());
      if (first_error.empty()) first_error = "view " + std::to_string(v) + ": " + e.what();
    }
  }
  if (fs.empty()) throw Error("Tsai multi-view: no view allows a single-view start (" + first_error + ")");
  auto median = [](std::vector<double> a) {
    std::nth_element(a.begin(), a.begin() + a.size() / 2, a.end());
    return a[a.size() / 2];
  };
  TsaiCamera start_cam;
  start_cam.sensor = sensor;
  start_cam.sx = sensor.sx;
  start_cam.f_mm = median(fs);
  start_cam.kappa1_per_mm2 = median(ks);
  start_cam.cx_px = sensor.cx_px, start_cam.cy_px = sensor.cy_px;
  for (size_t v = 0; v < views.size(); ++v) {
    if (starts[v]) continue;
    // Pose by PnP on Tsai-undistorted pixels with the median intrinsics.
    std::vector<cv::Point3d> obj;
    std::vector<cv::Point2d> img;
    const double fx = start_cam.sx * start_cam.f_mm / sensor.dpx_mm, fy = start_cam.f_mm / sensor.dpy_mm;
    for (const auto& p : views[v]) {
      const Eigen::Vector2d d = start_cam.SensorFromPixel(p.image_px);
      const Eigen::Vector2d u = d * (1 + start_cam.kappa1_per_mm2 * d.squaredNorm());
      obj.emplace_back(p.world_mm.x(), p.world_mm.y(), p.world_mm.z());
      img.emplace_back(u.x() * start_cam.sx / sensor.dpx_mm + start_cam.cx_px, u.y() / sensor.dpy_mm + start_cam.cy_px);
    }
    const cv::Mat K = (cv::Mat_<double>(3, 3) << fx, 0, start_cam.cx_px, 0, fy, start_cam.cy_px, 0, 0, 1);
    cv::Mat rvec, tvec, Rm;
    if (!cv::solvePnP(obj, img, K, cv::noArray(), rvec, tvec))
      throw Error("Tsai multi-view: view " + std::to_string(v) + ": no start pose");
    cv::Rodrigues(rvec, Rm);
    TsaiResult r;
    r.camera = start_cam;
    for (int i = 0; i < 3; ++i) {
      for (int j = 0; j < 3; ++j) r.camera.camera_from_world.R(i, j) = Rm.at<double>(i, j);
      r.camera.camera_from_world.t_mm[i] = tvec.at<double>(i);
    }
    starts[v] = r;
  }
  const int nv = static_cast<int>(views.size());
  int m = 0;
  for (const auto& v : views) m += 2 * static_cast<int>(v.size());
  const int ni = 4;  // f, kappa1, Cx, Cy
  const bool free_c = options.optimise_centre;
  Eigen::VectorXd x(ni + 6 * nv), lo(ni + 6 * nv), hi(ni + 6 * nv), typ(ni + 6 * nv);
  x[0] = start_cam.f_mm, x[1] = start_cam.kappa1_per_mm2, x[2] = sensor.cx_px, x[3] = sensor.cy_px;
  lo.head<4>() << 1e-6, -1, -1e5, -1e5;
  hi.head<4>() << 1e6, 1, 1e5, 1e5;
  if (!free_c) lo[2] = hi[2] = sensor.cx_px, lo[3] = hi[3] = sensor.cy_px;
  typ.head<4>() << 1, 1e-3, 100, 100;
  std::vector<Eigen::Matrix3d> R0(nv);
  for (int v = 0; v < nv; ++v) {
    R0[v] = starts[v]->camera.camera_from_world.R;
    x.segment<3>(ni + 6 * v).setZero();
    x.segment<3>(ni + 6 * v + 3) = starts[v]->camera.camera_from_world.t_mm;
    lo.segment<3>(ni + 6 * v).setConstant(-M_PI);
    hi.segment<3>(ni + 6 * v).setConstant(M_PI);
    lo.segment<3>(ni + 6 * v + 3).setConstant(-1e9);
    hi.segment<3>(ni + 6 * v + 3).setConstant(1e9);
    typ.segment<3>(ni + 6 * v).setOnes();
    typ.segment<3>(ni + 6 * v + 3).setConstant(100);
  }
  TsaiCamera base;
  base.sensor = sensor;
  base.sx = sensor.sx;
  auto camera_for = [&](const Eigen::VectorXd& p, int v) {
    TsaiCamera c = base;
    c.f_mm = p[0], c.kappa1_per_mm2 = p[1], c.cx_px = p[2], c.cy_px = p[3];
    c.camera_from_world.R = ExpSo3(p.segment<3>(ni + 6 * v)) * R0[v];
    c.camera_from_world.t_mm = p.segment<3>(ni + 6 * v + 3);
    return c;
  };
  auto residual = [&](const Eigen::VectorXd& p, Eigen::VectorXd* r) {
    r->resize(m);
    int k = 0;
    for (int v = 0; v < nv; ++v) {
      const TsaiCamera c = camera_for(p, v);
      for (const auto& pt : views[v]) {
        const auto q = c.Project(pt.world_mm);
        if (q)
          r->segment<2>(k) = *q - pt.image_px;
        else
          r->segment<2>(k).setConstant(1e3);
        k += 2;
      }
    }
  };
  // Jacobian by central differences but exploiting the block structure: a view's pose only moves
  // its own residuals.
  auto jacobian = [&](const Eigen::VectorXd& p, Eigen::MatrixXd* J) {
    J->setZero(m, p.size());
    Eigen::VectorXd rp, rm;
    for (int j = 0; j < ni; ++j) {
      const double h = 1e-6 * std::max(std::abs(p[j]), typ[j]);
      Eigen::VectorXd a = p, b = p;
      a[j] += h, b[j] -= h;
      residual(a, &rp);
      residual(b, &rm);
      J->col(j) = (rp - rm) / (2 * h);
    }
    int row = 0;
    for (int v = 0; v < nv; ++v) {
      const int rows = 2 * static_cast<int>(views[v].size());
      for (int j = 0; j < 6; ++j) {
        const int col = ni + 6 * v + j;
        const double h = 1e-6 * std::max(std::abs(p[col]), typ[col]);
        Eigen::VectorXd a = p, b = p;
        a[col] += h, b[col] -= h;
        const TsaiCamera ca = camera_for(a, v), cb = camera_for(b, v);
        for (int i = 0; i < rows / 2; ++i) {
          const auto qa = ca.Project(views[v][i].world_mm), qb = cb.Project(views[v][i].world_mm);
          if (qa && qb) J->block<2, 1>(row + 2 * i, col) = (*qa - *qb) / (2 * h);
        }
      }
      row += rows;
    }
  };
  LmOptions lm = options.lm;
  lm.lower = lo, lm.upper = hi, lm.typical = typ;
  TsaiMultiViewResult out;
  out.summary = SolveLeastSquares(residual, &x, lm, jacobian, callback);
  double sum = 0;
  int count = 0;
  for (int v = 0; v < nv; ++v) {
    const TsaiCamera c = camera_for(x, v);
    out.camera_from_target.push_back(c.camera_from_world);
    const double rms = TsaiRmsPx(c, views[v]);
    out.view_rms_px.push_back(rms);
    sum += rms * rms * views[v].size();
    count += static_cast<int>(views[v].size());
  }
  out.camera = camera_for(x, 0);
  out.summary.rms_px = std::sqrt(sum / count);
  return out;
}

}  // namespace facecap::calib
