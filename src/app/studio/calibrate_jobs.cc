// The Calibrate wizard's background work: live detection of the latest frame, capturing a view
// (full-precision detection, then the collector's verdict), the stereo solve with progress, the
// verification measurement, writing the printable target; and the step's per-frame tick.
#include <chrono>
#include <cmath>
#include <filesystem>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include "app/studio/calibrate_step.h"
#include "app/studio/studio_state.h"
#include "facecap/calib/printable_target.h"
#include "facecap/core/error.h"
#include "facecap/tracking/triangulation.h"

namespace facecap::app {
namespace {

namespace fs = std::filesystem;

double MeanDisplacement(const std::vector<Eigen::Vector2d>& a, const std::vector<Eigen::Vector2d>& b) {
  if (a.size() != b.size() || a.empty()) return 1e9;
  double sum = 0;
  for (size_t i = 0; i < a.size(); ++i) sum += (a[i] - b[i]).norm();
  return sum / a.size();
}

bool SourceRunning(const Studio& studio) {
  return studio.session.capture() && studio.session.capture()->Stats().state == SessionState::kRunning;
}

// Steady: the last two live detections (of different frames) agree within `px`.
bool TargetSteady(const CalibrateStepState& s, double px) {
  if (s.recent.size() < 2) return false;
  for (size_t i = s.recent.size() - 2; i + 1 < s.recent.size(); ++i)
    if (MeanDisplacement(s.recent[i].second, s.recent[i + 1].second) > px) return false;
  return true;
}

void BuildUndistortMaps(CalibrateStepState& s) {
  if (!s.result) return;  // a solve that left no result (tidy: clang-analyzer-core.NullDereference)
  const StereoRig& rig = s.result->rig.rig;
  const CameraIntrinsics* cams[2] = {&rig.left, &rig.right};
  for (int c = 0; c < 2; ++c) {
    cv::Mat K(3, 3, CV_64F), D(1, 5, CV_64F);
    const Eigen::Matrix3d k = cams[c]->K();
    for (int r = 0; r < 3; ++r)
      for (int q = 0; q < 3; ++q) K.at<double>(r, q) = k(r, q);
    for (int i = 0; i < 5; ++i) D.at<double>(0, i) = cams[c]->dist[i];
    cv::initUndistortRectifyMap(K, D, cv::Mat(), K, cv::Size(cams[c]->width_px, cams[c]->height_px), CV_16SC2,
                                s.undistort_maps[c][0], s.undistort_maps[c][1]);
  }
  s.undistorted_index = -1;
}

}  // namespace

void SetCalibrationTarget(Studio& studio, const std::string& spec) {
  CalibrateStepState& s = studio.calibrate;
  s.target_spec = spec;
  try {
    PlanarTarget target = ParseTargetSpec(spec);
    const bool changed = !s.target || s.target->spec != target.spec;
    s.target = std::move(target);
    s.target_error.clear();
    studio.session.UseCalibrationTarget(*s.target);  // another target drops the session's views
    if (changed) {
      s.recent.clear();
      s.live = {};
      s.rejected.clear();
      s.last_verdict.clear();
    }
  } catch (const std::exception& e) {
    s.target.reset();
    s.target_error = e.what();
  }
}

void SubmitCaptureView(Studio& studio, bool automatic) {
  CalibrateStepState& s = studio.calibrate;
  if (!s.target || s.capture_job.running() || studio.preview.frame.left.empty()) return;
  s.last_attempt_left = s.live.left.image_points_px;
  // Shares pixels; the pump replaces the preview's frame, never overwrites it.
  s.capture_job = studio.session.OfferCalibrationView(studio.preview.frame, automatic);
}

void SubmitSolve(Studio& studio) {
  CalibrateStepState& s = studio.calibrate;
  if (!studio.session.calibration_views() || !s.target || s.solve_job.running()) return;
  calib::StereoCalibrationOptions options;
  options.method = s.method;
  s.solve_job = studio.session.CalibrateViews(options);
}

void SubmitVerify(Studio& studio) {
  CalibrateStepState& s = studio.calibrate;
  if (!s.result || !s.target || s.verify_job.running() || studio.preview.frame.left.empty()) return;
  const StereoFrame frame = studio.preview.frame;
  const PlanarTarget target = *s.target;
  const StereoRig rig = s.result->rig.rig;
  auto out = std::make_shared<std::optional<VerifyMeasurement>>();
  auto message = std::make_shared<std::string>();
  s.verify_job = studio.jobs.Submit(
      "Verify rig",
      [frame, target, rig, out, message](JobContext&) {
        const calib::TargetDetection l = calib::DetectTarget(frame.left, target);
        const calib::TargetDetection r = calib::DetectTarget(frame.right, target);
        if (!l.found || !r.found) {
          *message = "target not seen: " + (l.found ? "right: " + r.reason : "left: " + l.reason);
          return;
        }
        std::vector<Eigen::Vector3d> points;
        for (size_t i = 0; i < l.image_points_px.size(); ++i) {
          const auto p = TriangulateStereo(rig, l.image_points_px[i], r.image_points_px[i]);
          if (!p) {
            *message = "point " + std::to_string(i) + " could not be triangulated (parallel rays)";
            return;
          }
          points.push_back(p->point_in_left_mm);
        }
        VerifyMeasurement m;
        m.frame_index = frame.index;
        m.pitch_nominal_mm = target.pitch_mm;
        double depth = 0, sum = 0, sum2 = 0;
        for (const auto& p : points) depth += p.z();
        m.distance_mm = depth / points.size();
        for (size_t i = 0; i < points.size(); ++i)
          for (size_t j = i + 1; j < points.size(); ++j) {
            const double nominal = (target.points_mm[i] - target.points_mm[j]).norm();
            if (std::abs(nominal - target.pitch_mm) > 1e-3 * target.pitch_mm) continue;
            const double d = (points[i] - points[j]).norm();
            sum += d;
            sum2 += d * d;
            ++m.pairs;
          }
        if (m.pairs > 0) {
          m.pitch_mean_mm = sum / m.pairs;
          m.pitch_std_mm = std::sqrt(std::max(0.0, sum2 / m.pairs - m.pitch_mean_mm * m.pitch_mean_mm));
        }
        const std::vector<double> errors =
            calib::TargetTriangulationErrors(rig, target, {l.image_points_px}, {r.image_points_px});
        double es = 0, es2 = 0;
        for (double e : errors) {
          es += e;
          es2 += e * e;
        }
        if (!errors.empty()) {
          m.fit_mean_mm = es / errors.size();
          m.fit_std_mm = std::sqrt(std::max(0.0, es2 / errors.size() - m.fit_mean_mm * m.fit_mean_mm));
        }
        *out = m;
      },
      [&studio, out, message] {
        CalibrateStepState& s = studio.calibrate;
        if (*out) s.verify = **out;
        s.verify_message = *message;
      });
}

void SubmitPrintTarget(Studio& studio) {
  CalibrateStepState& s = studio.calibrate;
  if (!s.target || s.print_job.running()) return;
  const PlanarTarget target = *s.target;
  const std::string path = s.print_path;
  const double dpi = s.print_dpi;
  s.print_job = studio.jobs.Submit(
      "Write target " + fs::path(path).filename().string(),
      [target, path, dpi](JobContext&) {
        if (fs::path(path).has_parent_path()) fs::create_directories(fs::path(path).parent_path());
        calib::WritePrintableTarget(target, path, dpi);
      },
      [&studio, path] {
        studio.calibrate.printed_path = fs::absolute(path).string();
        studio.log.Info("printable target written to " + studio.calibrate.printed_path +
                        " (print at 100% / actual size)");
      });
}

void TickCalibrateStep(Studio& studio) {
  CalibrateStepState& s = studio.calibrate;
  const session::CalibrationPart& calibration = studio.session.calibration();
  s.result = calibration.result ? &*calibration.result : nullptr;
  if (s.calibration_revision != calibration.revision) {  // a new solve: show its results
    s.calibration_revision = calibration.revision;
    BuildUndistortMaps(s);
    s.verify.reset();
    s.page = WizardPage::kResults;
  }
  if (!s.target && s.target_error.empty()) SetCalibrationTarget(studio, s.target_spec);
  // The verdict on a view just offered: the panel's line, and the recent rejections.
  if (s.views_revision != calibration.views_revision) {
    s.views_revision = calibration.views_revision;
    if (calibration.last_offer && calibration.last_offer->number != s.verdict_seen) {
      const session::CalibrationPart::Offer& o = *calibration.last_offer;
      s.verdict_seen = o.number;
      s.last_accepted = o.verdict.accepted;
      if (o.verdict.accepted) {
        s.last_verdict = o.name + " kept: sharpness " + std::to_string(o.verdict.sharpness).substr(0, 4) +
                         ", pose change " + std::to_string(o.verdict.pose_change).substr(0, 4);
      } else {
        s.last_verdict = o.name + " rejected: " + o.verdict.reason;
        s.rejected.push_front({o.name, o.verdict.reason});
        while (s.rejected.size() > 12) s.rejected.pop_back();
      }
    }
  }
  // Collect a finished live detection.
  if (s.detecting.valid() && s.detecting.wait_for(std::chrono::seconds(0)) == std::future_status::ready) {
    try {
      s.live = s.detecting.get();
      if (s.live.left.found && s.live.right.found) {
        if (s.recent.empty() || s.recent.back().first != s.live.frame_index)
          s.recent.emplace_back(s.live.frame_index, s.live.left.image_points_px);
        while (s.recent.size() > 4) s.recent.pop_front();
      } else {
        s.recent.clear();
      }
    } catch (const std::exception& e) {
      s.live = {};
      s.live.left.reason = e.what();
    }
  }
  if (studio.step != Step::kCalibrate || !s.target || !studio.session.capture()) return;

  // Live detection of the newest frame, one at a time, off the UI thread.
  const StereoFrame& frame = studio.preview.frame;
  if (!s.detecting.valid() && !frame.left.empty() && frame.index != s.live.frame_index) {
    const PlanarTarget target = *s.target;
    const StereoFrame copy = frame;  // shares pixels
    s.detecting = std::async(std::launch::async, [target, copy] {
      const auto t0 = std::chrono::steady_clock::now();
      LiveDetection d;
      d.frame_index = copy.index;
      calib::DetectionOptions fast;
      fast.fast = true;
      d.left = calib::DetectTarget(copy.left, target, fast);
      d.right = calib::DetectTarget(copy.right, target, fast);
      d.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      return d;
    });
  }

  // Automatic capture: steady, in both images, and moved away from the last attempt.
  const bool views_page = s.page == WizardPage::kViews;
  if ((s.auto_capture || s.demo) && views_page && SourceRunning(studio) && !s.capture_job.running() &&
      s.live.left.found && s.live.right.found && TargetSteady(s, 0.6)) {
    const double diagonal = std::hypot(frame.left.cols, frame.left.rows);
    if (MeanDisplacement(s.live.left.image_points_px, s.last_attempt_left) > 0.04 * diagonal &&
        s.live.frame_index == frame.index)
      SubmitCaptureView(studio, true);
  }
  // Demo: solve once enough views are in, then show the results.
  const calib::ViewCollector* views = studio.session.calibration_views();
  if (s.demo && views_page && views && static_cast<int>(views->views().size()) >= s.demo_views &&
      !s.solve_job.running() && !s.capture_job.running() && !s.result) {
    s.page = WizardPage::kSolve;
    SubmitSolve(studio);
  }
  // Verification, continuously on new frames.
  if (s.page == WizardPage::kVerify && s.verify_continuous && s.result && !s.verify_job.running() &&
      s.live.left.found && s.live.right.found && (!s.verify || s.verify->frame_index != frame.index))
    SubmitVerify(studio);

  // The undistorted preview: the step's own textures, drawn over the preview's (calibrate_overlay.cc).
  if (s.undistort_preview && s.result && !s.undistort_maps[0][0].empty() && !frame.left.empty() &&
      frame.index != s.undistorted_index && frame.left.size() == s.undistort_maps[0][0].size()) {
    cv::Mat undistorted;
    cv::remap(frame.left, undistorted, s.undistort_maps[0][0], s.undistort_maps[0][1], cv::INTER_LINEAR);
    s.undistorted[0].Upload(undistorted);
    cv::remap(frame.right, undistorted, s.undistort_maps[1][0], s.undistort_maps[1][1], cv::INTER_LINEAR);
    s.undistorted[1].Upload(undistorted);
    s.undistorted_index = frame.index;
  }
}

}  // namespace facecap::app
