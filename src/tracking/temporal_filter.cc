#include "facecap/tracking/temporal_filter.h"

#include <cmath>
#include <nlohmann/json.hpp>

#include "facecap/core/error.h"

namespace facecap {

const char* FilterKindName(FilterKind kind) {
  switch (kind) {
    case FilterKind::kNone: return "none";
    case FilterKind::kMean3: return "mean3";
    case FilterKind::kOneEuro: return "oneeuro";
  }
  return "?";
}

FilterKind FilterKindFromName(const std::string& name) {
  for (FilterKind k : {FilterKind::kNone, FilterKind::kMean3, FilterKind::kOneEuro})
    if (name == FilterKindName(k)) return k;
  throw Error("unknown filter '" + name + "' (expected none, mean3 or oneeuro)");
}

void FilterSettings::Check() const {
  if (mean_window < 1 || mean_window > 30) throw Error("filter: mean_window must be 1..30");
  if (!(min_cutoff_hz > 0)) throw Error("filter: min_cutoff_hz must be positive");
  if (!(beta >= 0)) throw Error("filter: beta must be >= 0");
  if (!(derivative_cutoff_hz > 0)) throw Error("filter: derivative_cutoff_hz must be positive");
}

nlohmann::json FilterSettings::ToJson() const {
  return {{"kind", FilterKindName(kind)},
          {"mean_window", mean_window},
          {"min_cutoff_hz", min_cutoff_hz},
          {"beta", beta},
          {"derivative_cutoff_hz", derivative_cutoff_hz}};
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

}  // namespace facecap
