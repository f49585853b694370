#include "facecap/session/live_link.h"

#include <algorithm>
#include <cmath>
#include <exception>
#include <limits>

namespace facecap::session {
namespace {

// The median / 95th percentile / largest of the window's latencies.
void Summarise(const std::vector<PacketLatency>& window, stream::StreamStats* s) {
  std::vector<double> v;
  v.reserve(window.size());
  for (const PacketLatency& p : window) v.push_back(p.latency_ms);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  if (v.empty()) {
    s->latency_median_ms = s->latency_p95_ms = s->latency_max_ms = nan;
    return;
  }
  std::sort(v.begin(), v.end());
  auto at = [&](double q) {
    return v[std::min(v.size() - 1, static_cast<size_t>(std::floor(q * (v.size() - 1) + 0.5)))];
  };
  s->latency_median_ms = at(0.5);
  s->latency_p95_ms = at(0.95);
  s->latency_max_ms = v.back();
}

}  // namespace

void LiveLink::Open(std::unique_ptr<stream::OscStreamer> streamer) {
  std::lock_guard<std::mutex> lock(mutex_);
  streamer_ = std::move(streamer);
  latencies_.clear();
  last_stats_ = streamer_ ? streamer_->counts() : stream::StreamStats{};
}

stream::StreamStats LiveLink::Close() {
  std::unique_ptr<stream::OscStreamer> closing;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (!streamer_) return {};
    last_stats_ = streamer_->counts();
    closing = std::move(streamer_);
  }
  return stats();
}

bool LiveLink::on() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return streamer_ != nullptr;
}

void LiveLink::Configure(LiveLinkNames names) {
  std::lock_guard<std::mutex> lock(mutex_);
  names_ = std::move(names);
}

void LiveLink::Send(const PerformOutput& out) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (!streamer_) return;
  try {
    std::vector<std::string> statuses(out.markers_in_head_mm.size());
    for (size_t i = 0; i < statuses.size(); ++i) statuses[i] = out.markers_in_head_mm[i] ? "tracked" : "lost";
    if (out.marker_status.size() == statuses.size()) statuses = out.marker_status;
    std::vector<std::string> labels = names_.marker_labels;
    labels.resize(out.markers_in_head_mm.size());
    stream::StreamFrame frame = stream::MakeStreamFrame(out.frame, out.arkit.value_or(perform::ArkitValues{}), out.head,
                                                        names_.dof_names, labels, out.markers_in_head_mm, statuses);
    if (!names_.character_targets.empty() && names_.character_targets.size() == out.character_weights.size()) {
      frame.blend_names = names_.character_targets;  // the character's own weights, by its own names
      frame.blend_values = out.character_weights;
    } else if (!out.arkit) {
      frame.blend_names.clear();
      frame.blend_values.clear();
    }
    if (streamer_->Send(frame)) {
      const double latency_ms = streamer_->counts().latency_latest_ms;
      if (std::isfinite(latency_ms)) {
        latencies_.push_back({out.frame.index, latency_ms});
        if (latencies_.size() > kLatencyCapacity) latencies_.pop_front();
      }
    }
    last_stats_ = streamer_->counts();
  } catch (const std::exception&) {
    // MakeStreamFrame only reads what the worker made; a failure leaves this frame unsent.
  }
}

stream::StreamStats LiveLink::stats() const {
  stream::StreamStats s;
  std::vector<PacketLatency> window;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    s = streamer_ ? streamer_->counts() : last_stats_;
    window.assign(latencies_.begin(), latencies_.end());
  }
  Summarise(window, &s);  // outside the lock: the worker's next send does not wait for the sort
  return s;
}

std::vector<PacketLatency> LiveLink::RecentLatencies() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return {latencies_.begin(), latencies_.end()};
}

}  // namespace facecap::session
