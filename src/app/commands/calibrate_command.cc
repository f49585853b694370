// facecap calibrate: Tsai or Zhang calibration of a stereo rig from image pairs (the session's
// Calibrate and UseRig operations, as the studio's wizard solves and saves), or of one camera from
// a Tsai point file (issue 5).
#include <glob.h>

#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "app/command.h"
#include "facecap/calib/rig_file.h"
#include "facecap/calib/stereo_calibration.h"
#include "facecap/calib/target_detector.h"
#include "facecap/calib/tsai.h"
#include "facecap/core/error.h"
#include "facecap/session/session.h"

namespace facecap::app {
namespace {

std::vector<std::string> Glob(const std::string& pattern, const char* which) {
  glob_t g{};
  std::vector<std::string> out;
  if (glob(pattern.c_str(), 0, nullptr, &g) == 0)
    for (size_t i = 0; i < g.gl_pathc; ++i) out.emplace_back(g.gl_pathv[i]);
  globfree(&g);
  if (out.empty()) throw Error(std::string("--") + which + ": no files match '" + pattern + "'");
  return out;  // glob() sorts
}

int RunSingle(const Args& args) {
  if (args.Get("method") != "tsai") throw Error("--points needs --method tsai");
  const auto points = calib::LoadTsaiPoints(args.Require("points"));
  const calib::TsaiSensor sensor = calib::ParseTsaiSensor(args.Require("sensor"));
  const calib::TsaiResult r = calib::CalibrateTsai(points, sensor);
  const calib::TsaiCamera& c = r.camera;
  const Eigen::Vector3d euler = EulerXyzFromRotation(c.camera_from_world.R) * (180.0 / M_PI);
  if (args.Has("json")) {
    nlohmann::json j;
    j["f_mm"] = c.f_mm;
    j["kappa1"] = c.kappa1_per_mm2;
    j["sx"] = c.sx;
    j["cx_px"] = c.cx_px;
    j["cy_px"] = c.cy_px;
    j["T_mm"] = {c.camera_from_world.t_mm.x(), c.camera_from_world.t_mm.y(), c.camera_from_world.t_mm.z()};
    j["R_deg"] = {euler.x(), euler.y(), euler.z()};
    j["coplanar"] = r.coplanar;
    j["rms_px"] = r.summary.rms_px;
    std::printf("%s\n", j.dump().c_str());
  } else {
    std::printf("Tsai (%s, %zu points): %s after %d iterations\n", r.coplanar ? "coplanar" : "non-coplanar",
                points.size(), r.summary.message.c_str(), r.summary.iterations);
    std::printf("  f = %.6f mm  kappa1 = %.6g /mm^2  sx = %.6f  Cx, Cy = %.3f, %.3f px\n", c.f_mm, c.kappa1_per_mm2,
                c.sx, c.cx_px, c.cy_px);
    std::printf("  T = [%.3f %.3f %.3f] mm  R (Rx Ry Rz, R = Rz Ry Rx) = [%.4f %.4f %.4f] deg\n",
                c.camera_from_world.t_mm.x(), c.camera_from_world.t_mm.y(), c.camera_from_world.t_mm.z(), euler.x(),
                euler.y(), euler.z());
    std::printf("  reprojection RMS %.4f px\n", r.summary.rms_px);
  }
  return r.summary.converged ? 0 : 1;
}

nlohmann::json CameraJson(const CameraIntrinsics& k, double rms) {
  return {{"fx_px", k.fx_px},
          {"fy_px", k.fy_px},
          {"cx_px", k.cx_px},
          {"cy_px", k.cy_px},
          {"dist", {k.dist[0], k.dist[1], k.dist[2], k.dist[3], k.dist[4]}},
          {"rms_px", rms}};
}

int RunStereo(const Args& args) {
  const calib::CalibrationMethod method = calib::ParseCalibrationMethod(args.Require("method"));
  const PlanarTarget target = ParseTargetSpec(args.Require("pattern"));
  const auto left_files = Glob(args.Require("left"), "left");
  const auto right_files = Glob(args.Require("right"), "right");
  const std::string out = args.Require("out");
  if (left_files.size() != right_files.size())
    throw Error("--left matches " + std::to_string(left_files.size()) + " files but --right matches " +
                std::to_string(right_files.size()));
  std::vector<cv::Mat> left, right;
  std::vector<std::string> names;
  for (size_t i = 0; i < left_files.size(); ++i) {
    left.push_back(cv::imread(left_files[i], cv::IMREAD_GRAYSCALE));
    right.push_back(cv::imread(right_files[i], cv::IMREAD_GRAYSCALE));
    if (left.back().empty()) throw Error(left_files[i] + ": cannot read image");
    if (right.back().empty()) throw Error(right_files[i] + ": cannot read image");
    names.push_back(left_files[i] + " | " + right_files[i]);
  }
  // The views as the studio's wizard hands them to the solve: the target detected in both images
  // of each pair (every pair the first pair's size).
  const cv::Size size = left[0].size();
  std::vector<calib::StereoObservation> views;
  for (size_t i = 0; i < left.size(); ++i) {
    if (left[i].size() != size || right[i].size() != size)
      throw Error("calibration: " + names[i] + " has a different image size from the first pair");
    views.push_back({names[i], calib::DetectTarget(left[i], target), calib::DetectTarget(right[i], target)});
  }
  calib::StereoCalibrationOptions options;
  options.method = method;
  session::Session session;
  session.log().SetEcho(false);  // the command prints its own messages
  session.WaitOrThrow(session.Calibrate(std::move(views), target, size, options));
  const calib::StereoCalibrationResult& r = *session.calibration().result;
  calib::SaveRig(out, r.rig);
  session.UseRig(r.rig.rig, out);
  const StereoRig& rig = r.rig.rig;
  const calib::RigErrors& e = r.rig.errors;
  FILE* log = args.Has("json") ? stderr : stdout;
  for (const auto& v : r.views)
    if (!v.used) std::fprintf(log, "rejected %s: %s\n", v.name.c_str(), v.reason.c_str());
  if (args.Has("json")) {
    nlohmann::json j;
    j["left"] = CameraJson(rig.left, e.left_rms_px);
    j["right"] = CameraJson(rig.right, e.right_rms_px);
    j["baseline_mm"] = rig.BaselineMm();
    const Eigen::Vector3d& t = rig.right_from_left.t_mm;
    j["T_mm"] = {t.x(), t.y(), t.z()};
    j["epipolar_rms_px"] = e.epipolar_rms_px;
    j["views_used"] = e.views_used;
    j["views_rejected"] = e.views_rejected;
    j["target_error_mm"] = {{"mean", e.target_error_mean_mm}, {"std", e.target_error_std_mm}};
    std::printf("%s\n", j.dump().c_str());
  } else {
    for (const auto& v : r.views)
      if (v.used)
        std::printf("view %s: left %.3f px, right %.3f px, epipolar %.3f px, target %.3f mm\n", v.name.c_str(),
                    v.left_rms_px, v.right_rms_px, v.epipolar_rms_px, v.target_error_mean_mm);
    std::printf("%s calibration, %d views used, %d rejected -> %s\n", r.rig.method.c_str(), e.views_used,
                e.views_rejected, out.c_str());
    std::printf("  left  fx %.3f fy %.3f cx %.3f cy %.3f, RMS %.4f px\n", rig.left.fx_px, rig.left.fy_px,
                rig.left.cx_px, rig.left.cy_px, e.left_rms_px);
    std::printf("  right fx %.3f fy %.3f cx %.3f cy %.3f, RMS %.4f px\n", rig.right.fx_px, rig.right.fy_px,
                rig.right.cx_px, rig.right.cy_px, e.right_rms_px);
    std::printf("  baseline %.3f mm, stereo RMS %.4f px, epipolar RMS %.4f px\n", rig.BaselineMm(), e.stereo_rms_px,
                e.epipolar_rms_px);
    std::printf("  target reconstruction error %.3f +- %.3f mm (mean +- std)\n", e.target_error_mean_mm,
                e.target_error_std_mm);
  }
  return 0;
}

int Run(const std::vector<std::string>& argv) {
  Args args(argv, {"method", "pattern", "left", "right", "out", "points", "sensor"}, {"json"});
  if (args.Has("points")) return RunSingle(args);
  return RunStereo(args);
}

FACECAP_COMMAND(
    {"calibrate", "calibrate a stereo rig (Tsai or Zhang) or one camera from a Tsai point file",
     "facecap calibrate --method tsai|zhang --pattern chessboard:NXxNY:SQUARE_MM|acircles:NXxNY:MM|circles30\n"
     "                  --left GLOB --right GLOB --out RIG.yml [--json]\n"
     "    calibrates a stereo rig from image pairs (sorted file names pair up); views where the\n"
     "    target is not fully seen in both images are listed with the reason.\n"
     "facecap calibrate --method tsai --points FILE\n"
     "                  --sensor Ncx=..,Nfx=..,dx=..,dy=..,dpx=..,dpy=..,Cx=..,Cy=..,sx=.. [--json]\n"
     "    calibrates one camera from a point file: lines 'xw yw zw Xf Yf' (mm, pixels);\n"
     "    coplanar when every zw is 0.\n"
     "--json prints one JSON object on stdout (single camera: f_mm kappa1 sx cx_px cy_px T_mm R_deg\n"
     "coplanar rms_px; rig: left right baseline_mm T_mm epipolar_rms_px views_used views_rejected\n"
     "target_error_mm).",
     Run});

}  // namespace
}  // namespace facecap::app
