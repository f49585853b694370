#include "facecap/tracking/temporal_filter.h"

#include <Eigen/Geometry>
#include <cmath>
#include <nlohmann/json.hpp>

#include "facecap/calib/rotation_util.h"
#include "facecap/core/error.h"

namespace facecap {

const char* FilterKindName(FilterKind kind) {
  switch (kind) {
    case FilterKind::kNone: return "none";
    case FilterKind::kMean3: return "mean3";
    case FilterKind::kOneEuro: return "oneeuro";
    case FilterKind::kCentred: return "centred";
  }
  return "?";
}

FilterKind FilterKindFromName(const std::string& name) {
  for (FilterKind k : {FilterKind::kNone, FilterKind::kMean3, FilterKind::kOneEuro, FilterKind::kCentred})
    if (name == FilterKindName(k)) return k;
  throw Error("unknown filter '" + name + "' (expected none, mean3, oneeuro or centred)");
}

void FilterSettings::Check() const {
  if (mean_window < 1 || mean_window > 30) throw Error("filter: mean_window must be 1..30");
  if (!(min_cutoff_hz > 0)) throw Error("filter: min_cutoff_hz must be positive");
  if (!(beta >= 0)) throw Error("filter: beta must be >= 0");
  if (!(derivative_cutoff_hz > 0)) throw Error("filter: derivative_cutoff_hz must be positive");
  if (centred_half_window < 1 || centred_half_window > 15) throw Error("filter: centred_half_window must be 1..15");
}

nlohmann::json FilterSettings::ToJson() const {
  return {{"kind", FilterKindName(kind)},
          {"mean_window", mean_window},
          {"min_cutoff_hz", min_cutoff_hz},
          {"beta", beta},
          {"derivative_cutoff_hz", derivative_cutoff_hz},
          {"centred_half_window", centred_half_window}};
}

FilterSettings FilterSettings::FromJson(const nlohmann::json& j, const std::string& source) {
  if (!j.is_object()) throw Error(source + ": filter settings must be a JSON object");
  FilterSettings s;
  try {
    if (j.contains("kind")) s.kind = FilterKindFromName(j.at("kind").get<std::string>());
    s.mean_window = j.value("mean_window", s.mean_window);
    s.min_cutoff_hz = j.value("min_cutoff_hz", s.min_cutoff_hz);
    s.beta = j.value("beta", s.beta);
    s.derivative_cutoff_hz = j.value("derivative_cutoff_hz", s.derivative_cutoff_hz);
    s.centred_half_window = j.value("centred_half_window", s.centred_half_window);
  } catch (const nlohmann::json::exception& e) {
    throw Error(source + ": malformed filter settings (" + e.what() + ")");
  } catch (const Error& e) {
    throw Error(source + ": " + e.what());
  }
  try {
    s.Check();
  } catch (const Error& e) {
    throw Error(source + ": " + e.what());
  }
  return s;
}

PointFilter::PointFilter(FilterSettings settings) : settings_(settings) { settings_.Check(); }

void PointFilter::Reset() {
  window_.clear();
  has_state_ = false;
}

namespace {
// Smoothing factor of a first-order low-pass with cutoff fc at sampling interval dt.
double Alpha(double fc_hz, double dt_s) {
  const double tau = 1.0 / (2 * M_PI * fc_hz);
  return 1.0 / (1.0 + tau / dt_s);
}
}  // namespace

Eigen::Vector3d PointFilter::Update(const Eigen::Vector3d& x, double t_s) {
  if (has_state_ && !(t_s > last_t_s_)) Reset();
  switch (settings_.kind) {
    case FilterKind::kNone:
    case FilterKind::kCentred:  // a take smoother (take_smoother.h): live samples pass through
      has_state_ = true;
      last_t_s_ = t_s;
      return x;
    case FilterKind::kMean3: {
      has_state_ = true;
      last_t_s_ = t_s;
      window_.push_back(x);
      while (static_cast<int>(window_.size()) > settings_.mean_window) window_.pop_front();
      Eigen::Vector3d sum = Eigen::Vector3d::Zero();
      for (const auto& v : window_) sum += v;
      return sum / static_cast<double>(window_.size());
    }
    case FilterKind::kOneEuro: {
      if (!has_state_) {
        has_state_ = true;
        last_t_s_ = t_s;
        x_hat_ = x;
        dx_hat_.setZero();
        return x;
      }
      const double dt = t_s - last_t_s_;
      last_t_s_ = t_s;
      const Eigen::Vector3d dx = (x - x_hat_) / dt;
      const double ad = Alpha(settings_.derivative_cutoff_hz, dt);
      dx_hat_ = ad * dx + (1 - ad) * dx_hat_;
      // One cutoff for the point (speed = |velocity|), so the three axes stay consistent.
      const double fc = settings_.min_cutoff_hz + settings_.beta * dx_hat_.norm();
      const double a = Alpha(fc, dt);
      x_hat_ = a * x + (1 - a) * x_hat_;
      return x_hat_;
    }
  }
  return x;
}

namespace {}  // namespace

PoseFilter::PoseFilter(FilterSettings settings) : settings_(settings), translation_(settings) { settings_.Check(); }

void PoseFilter::Reset() {
  translation_.Reset();
  window_.clear();
  has_state_ = false;
}

Rigid3d PoseFilter::Update(const Rigid3d& pose, double t_s) {
  if (has_state_ && !(t_s > last_t_s_)) Reset();
  Rigid3d out;
  out.t_mm = translation_.Update(pose.t_mm, t_s);
  switch (settings_.kind) {
    case FilterKind::kNone:
    case FilterKind::kCentred: out.R = pose.R; break;
    case FilterKind::kMean3: {
      window_.push_back(pose.R);
      while (static_cast<int>(window_.size()) > settings_.mean_window) window_.pop_front();
      Eigen::Vector3d mean = Eigen::Vector3d::Zero();
      for (const auto& R : window_) mean += calib::LogSo3(pose.R.transpose() * R);
      out.R = pose.R * calib::ExpSo3(mean / static_cast<double>(window_.size()));
      break;
    }
    case FilterKind::kOneEuro: {
      if (!has_state_) {
        R_hat_ = pose.R;
        rate_hat_.setZero();
        out.R = pose.R;
        break;
      }
      const double dt = t_s - last_t_s_;
      // The same cutoffs as the points, with rotation in rad scaled to mm at a 100 mm lever arm.
      const Eigen::Vector3d step = calib::LogSo3(R_hat_.transpose() * pose.R);
      const double ad = Alpha(settings_.derivative_cutoff_hz, dt);
      rate_hat_ = ad * (step / dt) + (1 - ad) * rate_hat_;
      const double fc = settings_.min_cutoff_hz + settings_.beta * 100.0 * rate_hat_.norm();
      R_hat_ = R_hat_ * calib::ExpSo3(Alpha(fc, dt) * step);
      out.R = R_hat_;
      break;
    }
  }
  has_state_ = true;
  last_t_s_ = t_s;
  return out;
}

}  // namespace facecap
