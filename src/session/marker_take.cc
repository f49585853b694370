#include "facecap/session/marker_take.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <map>
#include <random>

#include "facecap/capture/marker_layout.h"
#include "facecap/core/error.h"
#include "facecap/io/marker_csv.h"
#include "facecap/perform/face_loading.h"
#include "facecap/tracking/marker_layout.h"

namespace facecap::session {

std::vector<bool> DefaultLayoutAnchorFlags(const std::vector<std::string>& names) {
  try {
    return LoadDefaultTrackingLayout().AnchorFlags(names);
  } catch (const std::exception&) {
    return std::vector<bool>(names.size(), false);
  }
}

MarkerTake LoadMarkerTake(const std::string& path, bool use_carried) {
  return MarkerTakeFromRows(ReadMarkerCsv(path), path, use_carried);
}

MarkerTake MarkerTakeFromTracked(const std::vector<TrackedFrame>& frames, const std::vector<std::string>& names,
                                 const std::string& source, bool use_carried) {
  std::vector<MarkerCsvRow> rows;
  rows.reserve(frames.size() * names.size());
  for (const TrackedFrame& f : frames) {
    if (f.markers.size() != names.size())
      throw Error(source + ": frame " + std::to_string(f.index) + " has " + std::to_string(f.markers.size()) +
                  " markers, the layout " + std::to_string(names.size()));
    for (size_t i = 0; i < names.size(); ++i) rows.push_back(MarkerCsvRowOf(f, i, names[i]));
  }
  return MarkerTakeFromRows(rows, source, use_carried);
}

MarkerTake MarkerTakeFromRows(const std::vector<MarkerCsvRow>& rows, const std::string& source, bool use_carried) {
  if (rows.empty()) throw Error(source + ": no marker rows");
  MarkerTake take;
  take.source = source;
  std::map<std::string, int> label_index;
  std::map<int64_t, int> frame_index;
  for (const auto& r : rows) {
    if (!label_index.count(r.marker)) {
      label_index[r.marker] = static_cast<int>(take.names.size());
      take.names.push_back(r.marker);
    }
    frame_index[r.frame] = 0;
  }
  int k = 0;
  for (auto& [frame, index] : frame_index) {
    index = k++;
    take.frame_numbers.push_back(frame);
  }
  const size_t nl = take.names.size();
  take.times_s.assign(frame_index.size(), 0.0);
  take.in_head_mm.assign(frame_index.size(), std::vector<std::optional<Eigen::Vector3d>>(nl));
  take.seen_in_head_mm = take.in_left_mm = take.in_head_mm;
  take.status.assign(frame_index.size(), std::vector<std::string>(nl, "lost"));
  std::vector<Eigen::Vector3d> sum(nl, Eigen::Vector3d::Zero());
  std::vector<int> count(nl, 0);
  bool any_head = false;
  for (const auto& r : rows) {
    const int f = frame_index[r.frame], m = label_index[r.marker];
    take.times_s[f] = r.time_s;
    any_head = any_head || r.point_in_head_mm.has_value();
    take.seen_in_head_mm[f][m] = r.point_in_head_mm;
    take.in_left_mm[f][m] = r.point_in_left_mm;
    take.status[f][m] = r.status;
    // IK targets only from tracked markers (a carried marker holds a stale position; with
    // use_carried it is used as well); the neutral from every row that has one.
    if (r.status == "tracked" || (use_carried && r.status == "carried")) take.in_head_mm[f][m] = r.point_in_head_mm;
    if (r.point_in_head_mm && r.divergence_mm) {
      sum[m] += *r.point_in_head_mm - *r.divergence_mm;
      ++count[m];
    }
  }
  if (!any_head) throw Error(source + ": no head-frame positions (head_x_mm...): track with a neutral reference first");
  for (size_t f = 1; f < take.times_s.size(); ++f)
    if (!(take.times_s[f] > take.times_s[f - 1]))
      throw Error(source + ": frame " + std::to_string(take.frame_numbers[f]) +
                  " does not come later than the one before");
  if (take.times_s.size() > 1)
    take.rate_hz = (take.times_s.size() - 1) / std::max(1e-6, take.times_s.back() - take.times_s.front());
  take.neutral_in_head_mm.assign(nl, Eigen::Vector3d::Constant(std::nan("")));
  for (size_t m = 0; m < nl; ++m) {
    if (count[m] > 0) {
      take.neutral_in_head_mm[m] = sum[m] / count[m];
      continue;
    }
    for (const auto& frame : take.in_head_mm)
      if (frame[m]) {
        take.neutral_in_head_mm[m] = *frame[m];
        break;
      }
  }
  take.anchors = DefaultLayoutAnchorFlags(take.names);
  return take;
}

MarkerTake MakeSyntheticTake(const face::FaceModel& face, const std::vector<face::Expression>& expressions,
                             int neutral_frames, int frames, double noise_mm) {
  if (expressions.empty()) throw Error("synthetic take: no expressions loaded");
  std::vector<MarkerSpec> specs = LoadMarkerLayout(perform::DefaultLayoutPath());
  SnapMarkersToMesh(face.rest(), &specs);
  MarkerTake take;
  take.source = "synthetic";
  for (const auto& s : specs) take.names.push_back(s.name);
  take.anchors = DefaultLayoutAnchorFlags(take.names);
  // head_from_mesh: the head frame the tracker builds from the anchors is not the mesh frame.
  const Eigen::Matrix3d R =
      (Eigen::AngleAxisd(0.12, Eigen::Vector3d::UnitX()) * Eigen::AngleAxisd(-0.08, Eigen::Vector3d::UnitY()))
          .toRotationMatrix();
  const Eigen::Vector3d t(4.0, -30.0, -85.0);
  std::mt19937 rng(7);
  std::normal_distribution<double> noise(0.0, noise_mm);
  std::vector<Eigen::Vector3f> positions;
  const int total = neutral_frames + frames;
  const int n = static_cast<int>(expressions.size());
  for (int f = 0; f < total; ++f) {
    std::vector<double> dofs = face.RestDofs();
    if (f >= neutral_frames) {
      const double u = static_cast<double>(f - neutral_frames) / frames * n;
      const int k = std::min(static_cast<int>(u), n - 1);
      dofs = face::ExpressionDofs(face.rig(), expressions[k], 0.85 * std::sin(M_PI * std::clamp(u - k, 0.0, 1.0)));
    }
    face.DeformGeometric(dofs, &positions);
    std::vector<std::optional<Eigen::Vector3d>> row;
    for (const auto& s : specs) {
      const Eigen::Vector3d p = positions[s.vertex].cast<double>();
      row.push_back(R * p + t + Eigen::Vector3d(noise(rng), noise(rng), noise(rng)));
    }
    take.frame_numbers.push_back(f);
    take.times_s.push_back(f / take.rate_hz);
    take.in_head_mm.push_back(std::move(row));
    take.true_dofs.push_back(std::move(dofs));
  }
  take.neutral_in_head_mm.clear();
  for (const auto& s : specs)
    take.neutral_in_head_mm.push_back(R * face.rest().positions_mm[s.vertex].cast<double>() + t);
  return take;
}

}  // namespace facecap::session
