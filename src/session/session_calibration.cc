// The Session's calibration wizard views (calib/view_collector.h): the target they are of, each
// offered view detected at full precision on a worker and judged by the collector, the kept views
// solved by Calibrate (session.cc).
#include "facecap/calib/target_detector.h"
#include "facecap/session/session.h"

namespace facecap::session {

void Session::UseCalibrationTarget(const PlanarTarget& target) {
  if (calibration_target_ && calibration_target_->spec == target.spec) return;
  if (view_collector_ && !view_collector_->views().empty())
    log_.Warning("calibration target changed: the " + std::to_string(view_collector_->views().size()) +
                 " views taken of the previous target were dropped");
  calibration_target_ = target;
  view_collector_.reset();
  calibration_.last_offer.reset();
  ++calibration_.views_revision;
}

JobHandle Session::OfferCalibrationView(const StereoFrame& frame, bool automatic) {
  const std::string job_name = automatic ? "Capture view (auto)" : "Capture view";
  if (!calibration_target_) return jobs_.Finished(job_name, "choose the calibration target first");
  if (!frame.IsValid()) return jobs_.Finished(job_name, "no camera frame to take the view from");
  if (!view_collector_ || view_collector_->image_size() != frame.left.size()) {
    view_collector_ = std::make_unique<calib::ViewCollector>(*calibration_target_, frame.left.size());
    ++calibration_.views_revision;
  }
  const PlanarTarget target = *calibration_target_;
  const int number = ++calibration_.offers;
  const std::string name = "view " + std::to_string(number) + " (frame " + std::to_string(frame.index) + ")";
  auto detections = std::make_shared<std::pair<calib::TargetDetection, calib::TargetDetection>>();
  return jobs_.Submit(
      job_name,
      [frame, target, detections](JobContext&) {
        detections->first = calib::DetectTarget(frame.left, target);
        detections->second = calib::DetectTarget(frame.right, target);
      },
      [this, frame, target, detections, number, name, automatic] {
        // The target changed meanwhile: the view is of the old one.
        if (!view_collector_ || view_collector_->target().spec != target.spec) return;
        const calib::ViewVerdict v =
            view_collector_->Offer(frame.left, frame.right, detections->first, detections->second, name);
        calibration_.last_offer = CalibrationPart::Offer{number, name, v, automatic};
        ++calibration_.views_revision;
        if (v.accepted)
          log_.Info("calibration " + name + " kept: sharpness " + std::to_string(v.sharpness).substr(0, 4) +
                    ", pose change " + std::to_string(v.pose_change).substr(0, 4));
        else if (!automatic)
          log_.Warning("calibration " + name + " rejected: " + v.reason);
      });
}

void Session::RemoveCalibrationView(int index) {
  if (!view_collector_ || index < 0 || index >= static_cast<int>(view_collector_->views().size())) return;
  view_collector_->Remove(index);
  ++calibration_.views_revision;
}

JobHandle Session::CalibrateViews(const calib::StereoCalibrationOptions& options) {
  if (!view_collector_ || !calibration_target_)
    return jobs_.Finished("Calibrate (" + calib::MethodName(options.method) + ")", "no views of the target");
  return Calibrate(view_collector_->views(), *calibration_target_, view_collector_->image_size(), options);
}

}  // namespace facecap::session
