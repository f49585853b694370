// Calibration benchmarks: Tsai's solve, and facecap's detection + Zhang + stereo pipeline against
// plain OpenCV calls (findChessboardCorners + cornerSubPix + calibrateCamera + stereoCalibrate) on
// the same rendered views of the reference rig. Counters carry the errors against the truth.
#include <benchmark/benchmark.h>

#include <numeric>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>
#include <random>

#include "facecap/calib/stereo_calibration.h"
#include "facecap/calib/synthetic_views.h"
#include "facecap/calib/tsai.h"
#include "facecap/capture/target_renderer.h"

namespace {

using namespace facecap;
using namespace facecap::calib;

TsaiCamera BenchTsaiTruth() {
  TsaiCamera c;
  c.sensor.Ncx = c.sensor.Nfx = 640;
  c.sensor.dx_mm = c.sensor.dy_mm = c.sensor.dpx_mm = c.sensor.dpy_mm = 0.0056;
  c.sensor.cx_px = 320, c.sensor.cy_px = 240, c.sensor.sx = 1;
  c.f_mm = 4.3, c.kappa1_per_mm2 = 8e-3, c.cx_px = 324.5, c.cy_px = 236, c.sx = 1.0;
  c.camera_from_world.R = RotationFromEulerXyz(0.6, -0.25, 0.15);
  c.camera_from_world.t_mm = Eigen::Vector3d(-90, -60, 620);
  return c;
}

std::vector<TsaiPoint> BenchPoints(bool coplanar) {
  const TsaiCamera c = BenchTsaiTruth();
  std::mt19937 rng(1);
  std::normal_distribution<double> n(0, 0.1);
  std::vector<TsaiPoint> pts;
  for (double z : coplanar ? std::vector<double>{0} : std::vector<double>{0, 120})
    for (int j = 0; j < 8; ++j)
      for (int i = 0; i < 10; ++i) {
        const Eigen::Vector3d w(i * 20.0, j * 20.0, z);
        pts.push_back({w, *c.Project(w) + Eigen::Vector2d(n(rng), n(rng))});
      }
  return pts;
}

void BM_TsaiCoplanar80(benchmark::State& state) {
  const auto pts = BenchPoints(true);
  const TsaiSensor s = BenchTsaiTruth().sensor;
  double f = 0;
  for (auto _ : state) f = CalibrateTsai(pts, s).camera.f_mm;
  state.counters["f_err_mm"] = std::abs(f - 4.3);
}
BENCHMARK(BM_TsaiCoplanar80)->Unit(benchmark::kMicrosecond);

void BM_TsaiNonCoplanar160(benchmark::State& state) {
  const auto pts = BenchPoints(false);
  const TsaiSensor s = BenchTsaiTruth().sensor;
  double f = 0;
  for (auto _ : state) f = CalibrateTsai(pts, s).camera.f_mm;
  state.counters["f_err_mm"] = std::abs(f - 4.3);
}
BENCHMARK(BM_TsaiNonCoplanar160)->Unit(benchmark::kMicrosecond);

struct Views {
  StereoRig rig;
  PlanarTarget target;
  std::vector<cv::Mat> left, right;
};

const Views& RenderedViews(const std::string& spec) {
  static std::map<std::string, Views> cache;
  auto it = cache.find(spec);
  if (it != cache.end()) return it->second;
  Views v;
  v.rig = ReferenceStereoRig();
  v.target = ParseTargetSpec(spec);
  capture::TargetRenderOptions o;
  o.noise_sigma = 2;
  const auto poses = RandomTargetPoses(v.rig, v.target, 12, 42);
  for (size_t i = 0; i < poses.size(); ++i) {
    o.noise_seed = 2 * i;
    v.left.push_back(capture::RenderTarget(v.target, v.rig.left, poses[i], o));
    o.noise_seed = 2 * i + 1;
    v.right.push_back(capture::RenderTarget(v.target, v.rig.right, v.rig.right_from_left * poses[i], o));
  }
  return cache.emplace(spec, std::move(v)).first->second;
}

void Errors(benchmark::State& state, const StereoRig& truth, const StereoRig& est) {
  state.counters["baseline_err_mm"] = std::abs(est.BaselineMm() - truth.BaselineMm());
  state.counters["fx_err_px"] = std::abs(est.left.fx_px - truth.left.fx_px);
  state.counters["cx_err_px"] = std::abs(est.left.cx_px - truth.left.cx_px);
}

void FacecapPipeline(benchmark::State& state, const std::string& spec, CalibrationMethod method) {
  const Views& v = RenderedViews(spec);
  StereoCalibrationOptions o;
  o.method = method;
  StereoCalibrationResult r;
  for (auto _ : state) r = CalibrateStereoImages(v.left, v.right, v.target, o);
  Errors(state, v.rig, r.rig.rig);
  state.counters["target_err_mm"] = r.rig.errors.target_error_mean_mm;
}

void BM_FacecapZhangChessboard(benchmark::State& s) {
  FacecapPipeline(s, "chessboard:9x6:22", CalibrationMethod::kZhang);
}
void BM_FacecapZhangCircles30(benchmark::State& s) { FacecapPipeline(s, "circles30", CalibrationMethod::kZhang); }
void BM_FacecapTsaiCircles30(benchmark::State& s) { FacecapPipeline(s, "circles30", CalibrationMethod::kTsai); }
BENCHMARK(BM_FacecapZhangChessboard)->Unit(benchmark::kMillisecond)->Iterations(3);
BENCHMARK(BM_FacecapZhangCircles30)->Unit(benchmark::kMillisecond)->Iterations(3);
BENCHMARK(BM_FacecapTsaiCircles30)->Unit(benchmark::kMillisecond)->Iterations(3);

// Plain OpenCV, as in its stereo_calib sample: corners, 11x11 cornerSubPix, per-camera
// calibrateCamera, then stereoCalibrate with fixed intrinsics.
void BM_PlainOpenCvChessboard(benchmark::State& state) {
  const Views& v = RenderedViews("chessboard:9x6:22");
  const cv::Size pattern(9, 6);
  StereoRig est;
  for (auto _ : state) {
    std::vector<std::vector<cv::Point2f>> il, ir;
    std::vector<std::vector<cv::Point3f>> obj;
    for (size_t i = 0; i < v.left.size(); ++i) {
      std::vector<cv::Point2f> cl, cr;
      if (!cv::findChessboardCorners(v.left[i], pattern, cl) || !cv::findChessboardCorners(v.right[i], pattern, cr))
        continue;
      const cv::TermCriteria crit(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 30, 0.01);
      cv::cornerSubPix(v.left[i], cl, cv::Size(11, 11), cv::Size(-1, -1), crit);
      cv::cornerSubPix(v.right[i], cr, cv::Size(11, 11), cv::Size(-1, -1), crit);
      il.push_back(cl), ir.push_back(cr);
      std::vector<cv::Point3f> o;
      for (const auto& p : v.target.points_mm) o.emplace_back(p.x(), p.y(), 0);
      obj.push_back(o);
    }
    cv::Mat K1, D1, K2, D2, R, T, E, F;
    std::vector<cv::Mat> rv, tv;
    cv::calibrateCamera(obj, il, v.left[0].size(), K1, D1, rv, tv);
    cv::calibrateCamera(obj, ir, v.left[0].size(), K2, D2, rv, tv);
    cv::stereoCalibrate(obj, il, ir, K1, D1, K2, D2, v.left[0].size(), R, T, E, F, cv::CALIB_FIX_INTRINSIC);
    est.left.fx_px = K1.at<double>(0, 0), est.left.cx_px = K1.at<double>(0, 2);
    est.right_from_left.t_mm = Eigen::Vector3d(T.at<double>(0), T.at<double>(1), T.at<double>(2));
  }
  Errors(state, v.rig, est);
}
BENCHMARK(BM_PlainOpenCvChessboard)->Unit(benchmark::kMillisecond)->Iterations(3);

}  // namespace
