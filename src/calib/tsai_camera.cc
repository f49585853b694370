#include "facecap/calib/tsai_camera.h"

#include <Eigen/Dense>
#include <cmath>
#include <map>
#include <sstream>

#include "facecap/core/error.h"

namespace facecap::calib {
namespace {

// Residual between two undistortion maps (pixel -> undistorted pixel) over a grid of the image.
template <typename A, typename B>
ConversionResidual CompareUndistortion(int width, int height, const A& undistort_a, const B& undistort_b) {
  ConversionResidual res;
  double sum = 0;
  int n = 0;
  for (int j = 0; j <= 15; ++j)
    for (int i = 0; i <= 20; ++i) {
      const Eigen::Vector2d px((width - 1) * i / 20.0, (height - 1) * j / 15.0);
      const double d = (undistort_a(px) - undistort_b(px)).norm();
      res.max_px = std::max(res.max_px, d);
      sum += d * d;
      ++n;
    }
  res.rms_px = std::sqrt(sum / n);
  return res;
}

// Tsai's undistorted pixel: Xu = Xd (1 + kappa1 r^2) then back to pixels with the same scale.
Eigen::Vector2d TsaiUndistortPixel(const TsaiCamera& c, const Eigen::Vector2d& px) {
  const Eigen::Vector2d d = c.SensorFromPixel(px);
  const Eigen::Vector2d u = d * (1 + c.kappa1_per_mm2 * d.squaredNorm());
  return {c.sx * u.x() / c.sensor.dpx_mm + c.cx_px, u.y() / c.sensor.dpy_mm + c.cy_px};
}

double MaxCornerRadius(const CameraIntrinsics& k, bool undistorted) {
  double r = 0;
  for (double u : {-0.5, k.width_px - 0.5})
    for (double v : {-0.5, k.height_px - 0.5}) {
      const Eigen::Vector2d n = undistorted ? k.UndistortToNormalised({u, v})
                                            : Eigen::Vector2d((u - k.cx_px) / k.fx_px, (v - k.cy_px) / k.fy_px);
      r = std::max(r, n.norm());
    }
  return r;
}

}  // namespace

void TsaiSensor::Check() const {
  auto positive = [](double v, const char* name) {
    if (!(v > 0) || !std::isfinite(v)) throw Error(std::string("Tsai sensor: ") + name + " must be a positive number");
  };
  positive(Ncx, "Ncx");
  positive(Nfx, "Nfx");
  positive(dx_mm, "dx");
  positive(dy_mm, "dy");
  positive(dpx_mm, "dpx");
  positive(dpy_mm, "dpy");
  positive(sx, "sx");
  if (!std::isfinite(cx_px) || !std::isfinite(cy_px)) throw Error("Tsai sensor: Cx, Cy must be finite");
  const double derived = dx_mm * Ncx / Nfx;
  if (std::abs(dpx_mm - derived) > 1e-6 * derived) {
    std::ostringstream m;
    m << "Tsai sensor: dpx=" << dpx_mm << " but dx*Ncx/Nfx=" << derived;
    throw Error(m.str());
  }
}

TsaiSensor ParseTsaiSensor(const std::string& text) {
  std::map<std::string, double> kv;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    if (item.empty()) continue;
    const size_t eq = item.find('=');
    if (eq == std::string::npos) throw Error("--sensor: '" + item + "' is not KEY=VALUE");
    const std::string key = item.substr(0, eq), value = item.substr(eq + 1);
    static const char* known[] = {"Ncx", "Nfx", "dx", "dy", "dpx", "dpy", "Cx", "Cy", "sx"};
    bool ok = false;
    for (const char* k : known) ok |= key == k;
    if (!ok) throw Error("--sensor: unknown key '" + key + "' (Ncx,Nfx,dx,dy,dpx,dpy,Cx,Cy,sx)");
    size_t used = 0;
    double v = 0;
    try {
      v = std::stod(value, &used);
    } catch (...) {
      used = 0;
    }
    if (used == 0 || used != value.size() || !std::isfinite(v))
      throw Error("--sensor: " + key + "='" + value + "' is not a number");
    kv[key] = v;
  }
  for (const char* k : {"Ncx", "Nfx", "dx", "dy", "Cx", "Cy"})
    if (!kv.count(k)) throw Error(std::string("--sensor: missing ") + k);
  TsaiSensor s;
  s.Ncx = kv["Ncx"];
  s.Nfx = kv["Nfx"];
  s.dx_mm = kv["dx"];
  s.dy_mm = kv["dy"];
  s.dpx_mm = kv.count("dpx") ? kv["dpx"] : s.dx_mm * s.Ncx / s.Nfx;
  s.dpy_mm = kv.count("dpy") ? kv["dpy"] : s.dy_mm;
  s.cx_px = kv["Cx"];
  s.cy_px = kv["Cy"];
  s.sx = kv.count("sx") ? kv["sx"] : 1.0;
  s.Check();
  return s;
}

Eigen::Vector2d TsaiCamera::SensorFromPixel(const Eigen::Vector2d& px) const {
  return {sensor.dpx_mm * (px.x() - cx_px) / sx, sensor.dpy_mm * (px.y() - cy_px)};
}

std::optional<Eigen::Vector2d> TsaiCamera::Distort(const Eigen::Vector2d& u) const {
  // Solve ru = rd (1 + kappa1 rd^2) for rd by Newton from rd = ru (eq. 3-4 inverted).
  const double ru = u.norm();
  if (ru == 0 || kappa1_per_mm2 == 0) return u;
  const double k = kappa1_per_mm2;
  if (k < 0) {
    // rd + k rd^3 peaks at rd* = sqrt(-1 / (3k)) with value (2/3) rd*: beyond it, no solution.
    const double rd_star = std::sqrt(-1.0 / (3 * k));
    if (ru >= (2.0 / 3.0) * rd_star) return std::nullopt;
  }
  double rd = ru;
  for (int it = 0; it < 50; ++it) {
    const double g = rd + k * rd * rd * rd - ru;
    const double dg = 1 + 3 * k * rd * rd;
    const double step = g / dg;
    rd -= step;
    if (std::abs(step) < 1e-15 * (1 + rd)) break;
  }
  return u * (rd / ru);
}

std::optional<Eigen::Vector2d> TsaiCamera::Project(const Eigen::Vector3d& pw) const {
  const Eigen::Vector3d p = camera_from_world * pw;
  if (!(p.z() > 1e-9)) return std::nullopt;
  const auto d = Distort(Eigen::Vector2d(f_mm * p.x() / p.z(), f_mm * p.y() / p.z()));
  if (!d) return std::nullopt;
  return Eigen::Vector2d(sx * d->x() / sensor.dpx_mm + cx_px, d->y() / sensor.dpy_mm + cy_px);
}

CameraIntrinsics ToOpenCv(const TsaiCamera& c, int width_px, int height_px, ConversionResidual* residual) {
  if (width_px <= 0 || height_px <= 0) throw Error("ToOpenCv: image size must be positive");
  if (!(c.f_mm > 0) || !(c.sensor.dpx_mm > 0) || !(c.sensor.dpy_mm > 0) || !(c.sx > 0))
    throw Error("ToOpenCv: Tsai camera needs positive f, sx, dpx and dpy");
  CameraIntrinsics k;
  k.width_px = width_px;
  k.height_px = height_px;
  k.fx_px = c.sx * c.f_mm / c.sensor.dpx_mm;
  k.fy_px = c.f_mm / c.sensor.dpy_mm;
  k.cx_px = c.cx_px;
  k.cy_px = c.cy_px;
  // Normalised: x_u = x_d (1 + a r_d^2), a = kappa1 f^2. Fit r_d = r_u (1 + k1 r_u^2 + k2 r_u^4)
  // over r_d in [0, corner radius], weighted by r_d (uniform over the image area).
  const double a = c.kappa1_per_mm2 * c.f_mm * c.f_mm;
  const double rmax = MaxCornerRadius(k, false);
  Eigen::Matrix2d AtA = Eigen::Matrix2d::Zero();
  Eigen::Vector2d Atb = Eigen::Vector2d::Zero();
  for (int i = 1; i <= 200; ++i) {
    const double rd = rmax * i / 200.0;
    const double ru = rd * (1 + a * rd * rd);
    const double w = rd;
    const Eigen::Vector2d row(ru * ru * ru, ru * ru * ru * ru * ru);
    AtA += w * row * row.transpose();
    Atb += w * row * (rd - ru);
  }
  const Eigen::Vector2d k12 = AtA.ldlt().solve(Atb);
  k.dist = {k12[0], k12[1], 0, 0, 0};
  if (residual) {
    *residual = CompareUndistortion(
        width_px, height_px, [&](const Eigen::Vector2d& px) { return k.UndistortPixel(px); },
        [&](const Eigen::Vector2d& px) { return TsaiUndistortPixel(c, px); });
  }
  return k;
}

TsaiCamera FromOpenCv(const CameraIntrinsics& k, const TsaiSensor& sensor, ConversionResidual* residual) {
  if (!k.IsValid()) throw Error("FromOpenCv: invalid intrinsics");
  sensor.Check();
  TsaiCamera c;
  c.sensor = sensor;
  c.f_mm = k.fy_px * sensor.dpy_mm;
  c.sx = k.fx_px * sensor.dpx_mm / c.f_mm;
  c.cx_px = k.cx_px;
  c.cy_px = k.cy_px;
  // Fit x_u = x_d (1 + a r_d^2) to OpenCV's radial mapping, r_u in [0, corner radius].
  const double rmax_u = MaxCornerRadius(k, true);
  double num = 0, den = 0;
  for (int i = 1; i <= 200; ++i) {
    const double ru = rmax_u * i / 200.0, r2 = ru * ru;
    const double rd = ru * (1 + r2 * (k.dist[0] + r2 * (k.dist[1] + r2 * k.dist[4])));
    const double w = rd;
    num += w * rd * rd * rd * (ru - rd);
    den += w * std::pow(rd, 6);
  }
  const double a = den > 0 ? num / den : 0;
  c.kappa1_per_mm2 = a / (c.f_mm * c.f_mm);
  if (residual) {
    *residual = CompareUndistortion(
        k.width_px, k.height_px, [&](const Eigen::Vector2d& px) { return k.UndistortPixel(px); },
        [&](const Eigen::Vector2d& px) { return TsaiUndistortPixel(c, px); });
  }
  return c;
}

}  // namespace facecap::calib
