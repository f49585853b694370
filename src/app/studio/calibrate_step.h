// The Calibrate step of the studio's workflow: a wizard from the target to a saved stereo rig.
//   Target -> Print -> Views (live detection on both previews, manual or automatic capture,
//   coverage map, rejections with reasons) -> Solve (background, progress) -> Results (errors,
//   per-view residuals, undistorted preview) -> Verify (measured pitch at a new distance) -> Save.
// Detection, capture, solving and verification run off the UI thread (calibrate_jobs.cc).
#pragma once

#include <Eigen/Core>
#include <deque>
#include <future>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "app/studio/gl_renderer.h"
#include "app/studio/stereo_view.h"
#include "facecap/calib/stereo_calibration.h"
#include "facecap/calib/target_detector.h"
#include "facecap/calib/view_collector.h"
#include "facecap/core/planar_target.h"
#include "facecap/session/jobs.h"

namespace facecap::app {

struct Studio;

enum class WizardPage { kTarget = 0, kPrint, kViews, kSolve, kResults, kVerify, kSave };
inline constexpr const char* kWizardPageNames[] = {"Target", "Print", "Views", "Solve", "Results", "Verify", "Save"};

// The fast detection of the latest preview frame, both cameras.
struct LiveDetection {
  int64_t frame_index = -1;
  calib::TargetDetection left, right;
  double seconds = 0;  // time the detection took
};

// A view the wizard refused, and why.
struct RejectedView {
  std::string name;
  std::string reason;
};

// The verification: the target triangulated with the new rig at a distance of the user's choice.
struct VerifyMeasurement {
  int64_t frame_index = -1;
  double distance_mm = 0;    // mean depth of the triangulated points (left camera)
  double pitch_mean_mm = 0;  // neighbouring points' measured spacing
  double pitch_std_mm = 0;
  double pitch_nominal_mm = 0;
  int pairs = 0;                           // neighbour pairs measured
  double fit_mean_mm = 0, fit_std_mm = 0;  // rigid fit of all points to the layout
};

// The target the wizard calibrates with: one of the usual ones, or a spec typed in.
enum class TargetChoice { kCircles30, kChessboard, kAsymmetricCircles, kCustom };
// What the printable target is written as.
enum class PrintFormat { kPng, kSvg };

// What the Calibrate step keeps between frames.
struct CalibrateStepState {
  WizardPage page = WizardPage::kTarget;
  // Target and method.
  TargetChoice target_choice = TargetChoice::kCircles30;
  std::string target_spec = "circles30";
  std::optional<PlanarTarget> target;
  std::string target_error;
  calib::CalibrationMethod method = calib::CalibrationMethod::kZhang;
  // Print.
  std::string print_path;
  PrintFormat print_format = PrintFormat::kPng;
  int print_dpi = 300;
  std::string printed_path;
  bool printing = false;
  session::JobHandle print_job;
  ImageTexture target_preview;
  std::string target_preview_spec;                // the spec target_preview shows
  std::shared_ptr<cv::Mat> target_preview_image;  // rendered off-thread, uploaded on the UI thread
  // Live detection (all pages while the step is shown).
  std::future<LiveDetection> detecting;
  LiveDetection live;
  std::deque<std::pair<int64_t, std::vector<Eigen::Vector2d>>> recent;  // recent left detections
  bool show_ordering = true;
  bool show_coverage = true;
  // Views (the kept views are the session's: Session::calibration_views()).
  bool auto_capture = false;
  session::JobHandle capture_job;
  std::vector<Eigen::Vector2d> last_attempt_left;  // auto capture re-arms once the target moves away
  std::deque<RejectedView> rejected;
  std::string last_verdict;
  bool last_accepted = false;
  int views_revision = -1, verdict_seen = 0;  // the session's views and last verdict this panel shows
  // Solve.
  session::JobHandle solve_job;
  const calib::StereoCalibrationResult* result = nullptr;  // the session's calibration, this frame
  int calibration_revision = 0;                            // the solve the pages show
  // Results.
  bool undistort_preview = false;
  cv::Mat undistort_maps[2][2];    // [camera][map1, map2] for the current result
  int64_t undistorted_index = -1;  // the frame in `undistorted`; -1: none yet
  ImageTexture undistorted[2];     // the preview's frame undistorted (left, right)
  // Verify.
  bool verify_continuous = true;
  session::JobHandle verify_job;
  std::optional<VerifyMeasurement> verify;
  std::string verify_message;
  // Save.
  std::string rig_path;
  std::string load_path;
  // --calibrate-demo: capture automatically, solve at demo_views, show the results.
  bool demo = false;
  int demo_views = 6;
};

// Draws the step's panel in the workflow column; called only while the step is shown.
void DrawCalibrateStep(Studio& studio);
// Called every UI frame whatever step is shown (finishes background work, feeds live data).
void TickCalibrateStep(Studio& studio);

// Background work of the wizard (calibrate_jobs.cc).
void SetCalibrationTarget(Studio& studio, const std::string& spec);
void SubmitCaptureView(Studio& studio, bool automatic);
void SubmitSolve(Studio& studio);
void SubmitVerify(Studio& studio);
void SubmitPrintTarget(Studio& studio);
bool JobRunning(const session::JobHandle& job);
// Draws the detections (and coverage) over one camera image; set as studio.stereo_hooks.overlay.
void DrawCalibrationOverlay(Studio& studio, ImDrawList* draw, int camera, const ImagePlacement& place);
// The coverage maps of the kept views, drawn into the panel (left and right side by side).
void DrawCoverageMaps(const calib::ViewCollector* collector, float width);

}  // namespace facecap::app
