#include "facecap/perform/rom_take.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include "facecap/core/error.h"

namespace facecap::perform {
namespace {

constexpr double kNan = std::numeric_limits<double>::quiet_NaN();

int64_t ParseFrame(const std::string& s, const std::string& where, const std::string& item) {
  if (s.empty() || s.find_first_not_of("0123456789") != std::string::npos || s.size() > 15)
    throw Error(where + ": '" + item + "' is not a frame range (first-last, whole frame numbers >= 0)");
  return std::stoll(s);
}

// Per marker, the mean over frames [f - h, f + h] of the take (seen frames only; NaN when none).
std::vector<Eigen::Vector3d> LocalMean(const MarkerFrames& frames, int f, int h) {
  const size_t markers = frames[f].size();
  std::vector<Eigen::Vector3d> sum(markers, Eigen::Vector3d::Zero());
  std::vector<int> count(markers, 0);
  const int n = static_cast<int>(frames.size());
  for (int g = std::max(0, f - h); g <= std::min(n - 1, f + h); ++g)
    for (size_t j = 0; j < markers && j < frames[g].size(); ++j)
      if (frames[g][j] && frames[g][j]->allFinite()) sum[j] += *frames[g][j], ++count[j];
  for (size_t j = 0; j < markers; ++j)
    sum[j] = count[j] ? Eigen::Vector3d(sum[j] / count[j]) : Eigen::Vector3d(kNan, kNan, kNan);
  return sum;
}

int SeenCount(const std::vector<std::optional<Eigen::Vector3d>>& frame) {
  int seen = 0;
  for (const auto& p : frame) seen += p && p->allFinite();
  return seen;
}

}  // namespace

std::string FrameRange::ToString() const {
  const std::string span = first == last ? std::to_string(first) : std::to_string(first) + "-" + std::to_string(last);
  return name.empty() ? span : name + ":" + span;
}

std::vector<FrameRange> ParseFrameRanges(const std::string& text, const std::string& where) {
  std::vector<FrameRange> out;
  std::stringstream in(text);
  std::string item;
  while (std::getline(in, item, ',')) {
    item.erase(0, item.find_first_not_of(" \t"));
    item.erase(item.find_last_not_of(" \t") + 1);
    if (item.empty()) continue;
    FrameRange r;
    std::string span = item;
    if (const size_t colon = item.find(':'); colon != std::string::npos) {
      r.name = item.substr(0, colon);
      span = item.substr(colon + 1);
      if (r.name.empty()) throw Error(where + ": '" + item + "' has an empty name before ':'");
    }
    const size_t dash = span.find('-');
    r.first = ParseFrame(dash == std::string::npos ? span : span.substr(0, dash), where, item);
    r.last = dash == std::string::npos ? r.first : ParseFrame(span.substr(dash + 1), where, item);
    if (r.last < r.first) throw Error(where + ": '" + item + "' ends before it starts");
    if (r.name.empty()) r.name = "hold_" + std::to_string(out.size() + 1);
    out.push_back(r);
  }
  if (out.empty()) throw Error(where + ": no frame range given (e.g. 30-45,smile:60-75)");
  return out;
}

bool HoldDetectionOptions::IsValid(std::string* error) const {
  auto fail = [&](const char* why) {
    if (error) *error = why;
    return false;
  };
  if (!(still_mm_per_frame > 0) || !std::isfinite(still_mm_per_frame)) return fail("still_mm_per_frame must be > 0");
  if (min_frames < 1) return fail("min_frames must be >= 1");
  if (trim_frames < 0) return fail("trim_frames must be >= 0");
  if (!(min_move_mm >= 0) || !std::isfinite(min_move_mm)) return fail("min_move_mm must be >= 0");
  return true;
}

std::vector<FrameRange> DetectHolds(const MarkerFrames& frames, const std::vector<int64_t>& frame_numbers,
                                    const std::vector<Eigen::Vector3d>& neutral_in_head_mm,
                                    const HoldDetectionOptions& options) {
  std::string why;
  if (!options.IsValid(&why)) throw Error("hold detection: " + why);
  if (frames.size() != frame_numbers.size())
    throw Error("hold detection: " + std::to_string(frames.size()) + " frames but " +
                std::to_string(frame_numbers.size()) + " frame numbers");
  const int n = static_cast<int>(frames.size());
  const size_t markers = neutral_in_head_mm.size();
  for (int f = 0; f < n; ++f)
    if (frames[f].size() != markers)
      throw Error("hold detection: frame " + std::to_string(frame_numbers[f]) + " has " +
                  std::to_string(frames[f].size()) + " markers, the neutral " + std::to_string(markers));
  // Still frames: the speed of each marker's local mean (+-2 frames, so tracking noise averages
  // out), central differences, below the threshold for every marker seen.
  std::vector<std::vector<Eigen::Vector3d>> smooth(n);
  for (int f = 0; f < n; ++f) smooth[f] = LocalMean(frames, f, 2);
  std::vector<char> still(n, 0);
  for (int f = 0; f < n; ++f) {
    if (2 * SeenCount(frames[f]) < static_cast<int>(markers)) continue;
    const int a = std::max(0, f - 1), b = std::min(n - 1, f + 1);
    double speed = 0;
    for (size_t j = 0; j < markers; ++j) {
      const Eigen::Vector3d d = smooth[b][j] - smooth[a][j];
      if (d.allFinite() && b > a) speed = std::max(speed, d.norm() / (b - a));
    }
    still[f] = speed <= options.still_mm_per_frame;
  }
  std::vector<FrameRange> holds;
  for (int f = 0; f < n;) {
    if (!still[f]) {
      ++f;
      continue;
    }
    int g = f;
    while (g + 1 < n && still[g + 1] && frame_numbers[g + 1] == frame_numbers[g] + 1) ++g;
    const int first = f + options.trim_frames, last = g - options.trim_frames;
    f = g + 1;
    if (last - first + 1 < options.min_frames) continue;
    FrameRange r{"", frame_numbers[first], frame_numbers[last]};
    const std::vector<Eigen::Vector3d> pose = MeanPose(frames, frame_numbers, r);
    double move = 0;
    for (size_t j = 0; j < markers; ++j) {
      const Eigen::Vector3d d = pose[j] - neutral_in_head_mm[j];
      if (d.allFinite()) move = std::max(move, d.norm());
    }
    if (move < options.min_move_mm) continue;  // the neutral again
    r.name = "hold_" + std::to_string(holds.size() + 1);
    holds.push_back(r);
  }
  return holds;
}

std::vector<Eigen::Vector3d> MeanPose(const MarkerFrames& frames, const std::vector<int64_t>& frame_numbers,
                                      const FrameRange& range, double min_coverage) {
  if (frames.size() != frame_numbers.size())
    throw Error("mean pose: " + std::to_string(frames.size()) + " frames but " + std::to_string(frame_numbers.size()) +
                " frame numbers");
  size_t markers = 0;
  int in_range = 0;
  for (size_t f = 0; f < frames.size(); ++f)
    if (frame_numbers[f] >= range.first && frame_numbers[f] <= range.last) markers = frames[f].size(), ++in_range;
  if (in_range == 0) throw Error("range " + range.ToString() + ": the take has no frame in it");
  std::vector<Eigen::Vector3d> sum(markers, Eigen::Vector3d::Zero());
  std::vector<int> count(markers, 0);
  for (size_t f = 0; f < frames.size(); ++f) {
    if (frame_numbers[f] < range.first || frame_numbers[f] > range.last) continue;
    if (frames[f].size() != markers) throw Error("range " + range.ToString() + ": frames disagree in marker count");
    for (size_t j = 0; j < markers; ++j)
      if (frames[f][j] && frames[f][j]->allFinite()) sum[j] += *frames[f][j], ++count[j];
  }
  for (size_t j = 0; j < markers; ++j)
    sum[j] = count[j] > 0 && count[j] >= min_coverage * in_range ? Eigen::Vector3d(sum[j] / count[j])
                                                                 : Eigen::Vector3d(kNan, kNan, kNan);
  return sum;
}

nlohmann::json RomFit::ToJson(const std::string& take_path) const {
  nlohmann::json j;
  j["take"] = take_path;
  j["neutral"] = neutral.first < 0 ? nlohmann::json() : nlohmann::json(neutral.ToString());
  j["holds"] = nlohmann::json::array();
  for (const auto& h : holds) j["holds"].push_back(h.ToString());
  j["markers"] = markers;
  j["initial_rms_mm"] = summary.initial_rms_mm;
  j["final_rms_mm"] = summary.final_rms_mm;
  j["muscles_fitted"] = summary.muscles_fitted;
  j["iterations"] = summary.iterations;
  j["message"] = summary.message;
  return j;
}

RomFit FitRigToRomTake(const face::FaceModel& face, const Correspondences& correspondences, const Rbf3d& marker_to_mesh,
                       const std::vector<std::string>& take_names, const MarkerFrames& frames,
                       const std::vector<int64_t>& frame_numbers,
                       const std::vector<Eigen::Vector3d>& neutral_in_head_mm, const RomDescription& rom,
                       const ActorFitOptions& options) {
  if (!marker_to_mesh.IsFitted()) throw Error("ROM fit: the marker-to-mesh RBF is not fitted (fit it in the Map step)");
  if (neutral_in_head_mm.size() != take_names.size())
    throw Error("ROM fit: " + std::to_string(neutral_in_head_mm.size()) + " neutral markers for " +
                std::to_string(take_names.size()) + " markers in the take");
  correspondences.CheckAgainstMesh(face.rest().VertexCount(), "ROM fit");
  RomFit fit;
  fit.neutral = {"neutral", -1, -1};
  std::vector<Eigen::Vector3d> neutral = neutral_in_head_mm;
  if (rom.neutral) {
    fit.neutral = *rom.neutral;
    fit.neutral.name = "neutral";
    neutral = MeanPose(frames, frame_numbers, fit.neutral);
  }
  fit.holds = rom.holds.empty() ? DetectHolds(frames, frame_numbers, neutral, rom.detection) : rom.holds;
  if (fit.holds.empty())
    throw Error(
        "ROM fit: no held expression found in the take (hold each expression still for a moment, or give "
        "the frame ranges)");
  // The markers that take part: paired with a vertex and seen in the neutral.
  std::vector<int> take_index, vertices;
  const auto& names = correspondences.marker_names();
  for (size_t i = 0; i < take_names.size(); ++i) {
    const auto it = std::find(names.begin(), names.end(), take_names[i]);
    if (it == names.end() || !neutral[i].allFinite()) continue;
    const auto vertex = correspondences.VertexOf(static_cast<int>(it - names.begin()));
    if (!vertex) continue;
    take_index.push_back(static_cast<int>(i));
    vertices.push_back(*vertex);
    fit.markers.push_back(take_names[i]);
  }
  if (vertices.size() < 3)
    throw Error("ROM fit: only " + std::to_string(vertices.size()) +
                " markers of the take are paired with a vertex and seen in the neutral; need 3");
  // Held targets in mesh space, as the pipeline forms its IK targets.
  std::vector<std::vector<Eigen::Vector3d>> held;
  for (const FrameRange& h : fit.holds) {
    const std::vector<Eigen::Vector3d> pose = MeanPose(frames, frame_numbers, h);
    if (pose.size() != take_names.size())
      throw Error("ROM fit: hold " + h.ToString() + " has " + std::to_string(pose.size()) + " markers, the take " +
                  std::to_string(take_names.size()));
    held.emplace_back();
    for (size_t k = 0; k < vertices.size(); ++k) {
      const int i = take_index[k];
      held.back().push_back(pose[i].allFinite()
                                ? Eigen::Vector3d(face.rest().positions_mm[vertices[k]].cast<double>() +
                                                  marker_to_mesh.Map(pose[i]) - marker_to_mesh.Map(neutral[i]))
                                : Eigen::Vector3d(kNan, kNan, kNan));
    }
  }
  fit.rig = FitRigToActor(face, vertices, held, options, &fit.summary);
  return fit;
}

}  // namespace facecap::perform
