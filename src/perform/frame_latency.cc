#include "facecap/perform/frame_latency.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <vector>

#include "facecap/core/error.h"

namespace facecap::perform {

double SteadyClockNowS() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

void CaptureClock::Observe(double source_time_s, double host_arrival_s) {
  if (!std::isfinite(source_time_s) || !std::isfinite(host_arrival_s)) return;
  const double delay_s = host_arrival_s - source_time_s;
  // A timestamp slightly ahead of its arrival is clock jitter between the driver and us.
  const bool same = std::abs(delay_s) < same_clock_s && delay_s > -0.05;
  if (!observed_ || same != same_clock_ || (!same && delay_s > offset_s_ + jump_s)) {
    observed_ = true;
    same_clock_ = same;
    offset_s_ = same ? 0.0 : delay_s;
    return;
  }
  if (!same) offset_s_ = std::min(offset_s_, delay_s);
}

double CaptureClock::ToHost(double source_time_s) const {
  if (!observed_ || !std::isfinite(source_time_s)) return std::numeric_limits<double>::quiet_NaN();
  return source_time_s + offset_s_;
}

void CaptureClock::Reset() {
  observed_ = same_clock_ = false;
  offset_s_ = 0.0;
}

LatencyWindow::LatencyWindow(size_t capacity) : capacity_(capacity) {
  if (capacity == 0) throw Error("latency window: the capacity must be at least 1 frame");
}

void LatencyWindow::Add(double latency_ms) {
  if (!std::isfinite(latency_ms)) return;
  values_.push_back(latency_ms);
  while (values_.size() > capacity_) values_.pop_front();
}

double LatencyWindow::MedianMs() const {
  if (values_.empty()) return std::numeric_limits<double>::quiet_NaN();
  std::vector<double> v(values_.begin(), values_.end());
  const size_t mid = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + mid, v.end());
  if (v.size() % 2 == 1) return v[mid];
  const double upper = v[mid];
  const double lower = *std::max_element(v.begin(), v.begin() + mid);
  return 0.5 * (lower + upper);
}

double LatencyWindow::WorstMs() const {
  if (values_.empty()) return std::numeric_limits<double>::quiet_NaN();
  return *std::max_element(values_.begin(), values_.end());
}

double LatencyWindow::LatestMs() const {
  return values_.empty() ? std::numeric_limits<double>::quiet_NaN() : values_.back();
}

}  // namespace facecap::perform
