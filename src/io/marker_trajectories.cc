#include "facecap/io/marker_trajectories.h"

#include <cmath>
#include <set>

#include "facecap/core/error.h"

namespace facecap {

void MarkerTrajectories::Validate(const std::string& where) const {
  if (labels.empty()) throw Error(where + ": no marker labels");
  std::set<std::string> seen;
  for (const auto& l : labels) {
    if (l.empty()) throw Error(where + ": an empty marker label");
    if (!seen.insert(l).second) throw Error(where + ": marker label '" + l + "' appears twice");
  }
  if (!(rate_hz > 0) || !std::isfinite(rate_hz)) throw Error(where + ": the frame rate must be positive");
  if (first_frame < 1) throw Error(where + ": first_frame must be >= 1");
  for (size_t f = 0; f < frames.size(); ++f) {
    if (frames[f].size() != labels.size())
      throw Error(where + ": frame " + std::to_string(f) + " has " + std::to_string(frames[f].size()) +
                  " markers, expected " + std::to_string(labels.size()));
    for (size_t m = 0; m < labels.size(); ++m)
      if (frames[f][m].position_mm && !frames[f][m].position_mm->allFinite())
        throw Error(where + ": frame " + std::to_string(f) + " marker '" + labels[m] + "' is not finite");
  }
}

MarkerTrajectories TrajectoriesFromTrackedFrames(const std::vector<std::string>& labels,
                                                 const std::vector<TrackedFrame>& frames, double rate_hz,
                                                 TrajectoryFrame which) {
  MarkerTrajectories t;
  t.labels = labels;
  t.rate_hz = rate_hz;
  for (const TrackedFrame& f : frames) {
    if (f.markers.size() != labels.size())
      throw Error("trajectories: frame " + std::to_string(f.index) + " has " + std::to_string(f.markers.size()) +
                  " markers for " + std::to_string(labels.size()) + " labels");
    std::vector<MarkerTrajectories::Sample> row(labels.size());
    for (size_t m = 0; m < labels.size(); ++m) {
      const TrackedMarker& tm = f.markers[m];
      const auto& p = which == TrajectoryFrame::kHead ? tm.point_in_head_mm : tm.point_in_left_mm;
      if (tm.status == MarkerStatus::kLost || !p) continue;
      row[m].position_mm = *p;
      row[m].residual = tm.status == MarkerStatus::kTracked ? std::max(1e-3, tm.reprojection_error_px) : 0.0;
    }
    t.frames.push_back(std::move(row));
  }
  return t;
}

}  // namespace facecap
