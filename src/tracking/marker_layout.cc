#include "facecap/tracking/marker_layout.h"
#include "facecap/core/assets.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <set>

#include "facecap/capture/marker_layout.h"
#include "facecap/core/error.h"
#include "facecap/core/json_file.h"

namespace facecap {
namespace {

std::string Fixed(double value, int decimals) {
  char text[32];
  std::snprintf(text, sizeof text, "%.*f", decimals, value);
  return text;
}

}  // namespace

std::vector<int> MarkerLayout::AnchorIndices() const {
  std::vector<int> out;
  for (int i = 0; i < size(); ++i)
    if (markers[i].anchor) out.push_back(i);
  return out;
}

std::optional<int> MarkerLayout::IndexOf(const std::string& marker_name) const {
  for (int i = 0; i < size(); ++i)
    if (markers[i].name == marker_name) return i;
  return std::nullopt;
}

std::vector<std::string> MarkerLayout::Names() const {
  std::vector<std::string> out;
  for (const auto& m : markers) out.push_back(m.name);
  return out;
}

std::vector<bool> MarkerLayout::AnchorFlags(const std::vector<std::string>& marker_names) const {
  std::vector<bool> flags;
  for (const std::string& name : marker_names) {
    const std::optional<int> k = IndexOf(name);
    flags.push_back(k && markers[*k].anchor);
  }
  return flags;
}

void MarkerLayout::Validate(const std::string& source) const {
  if (markers.size() < 3) throw Error(source + ": a layout needs at least 3 markers");
  std::set<std::string> seen;
  for (const auto& m : markers) {
    if (m.name.empty()) throw Error(source + ": a marker has an empty name");
    if (m.name.find_first_of(",\t\n\r\" ") != std::string::npos)
      throw Error(source + ": marker name '" + m.name + "' contains spaces, commas, tabs or quotes");
    if (!seen.insert(m.name).second) throw Error(source + ": marker '" + m.name + "' appears twice");
    if (!m.position_mm.allFinite()) throw Error(source + ": marker '" + m.name + "' has a non-finite position");
  }
  // A face layout fits in a head and its stickers do not overlap: anything else is a typing slip
  // or another unit than mm, which would only show later as a template that never initialises.
  Eigen::Vector3d centre_mm;  // the per-axis median: a stray marker does not move it
  for (int axis = 0; axis < 3; ++axis) {
    std::vector<double> values;
    for (const auto& m : markers) values.push_back(m.position_mm[axis]);
    std::nth_element(values.begin(), values.begin() + values.size() / 2, values.end());
    centre_mm[axis] = values[values.size() / 2];
  }
  for (size_t i = 0; i < markers.size(); ++i) {
    const double from_centre_mm = (markers[i].position_mm - centre_mm).norm();
    if (from_centre_mm > kMaxLayoutRadiusMm)
      throw Error(source + ": marker '" + markers[i].name + "' is " + std::to_string(std::lround(from_centre_mm)) +
                  " mm from the layout's centre; a face layout spans less than " +
                  std::to_string(std::lround(2 * kMaxLayoutRadiusMm)) + " mm (are the positions in mm?)");
    for (size_t k = 0; k < i; ++k) {
      const double apart_mm = (markers[i].position_mm - markers[k].position_mm).norm();
      if (apart_mm < kMinMarkerSpacingMm)
        throw Error(source + ": markers '" + markers[k].name + "' and '" + markers[i].name + "' are " +
                    Fixed(apart_mm, 2) + " mm apart; two stickers need at least " + Fixed(kMinMarkerSpacingMm, 1) +
                    " mm between their centres");
    }
  }
  const std::vector<int> anchors = AnchorIndices();
  if (anchors.size() < 3)
    throw Error(source + ": a layout needs at least 3 anchors for the head frame (has " +
                std::to_string(anchors.size()) + ")");
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  for (int i : anchors) c += markers[i].position_mm;
  c /= anchors.size();
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (int i : anchors) cov += (markers[i].position_mm - c) * (markers[i].position_mm - c).transpose();
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(cov);
  if (es.eigenvalues()(1) < 1.0)  // second-largest spread below 1 mm: collinear anchors
    throw Error(source + ": the anchors are (nearly) collinear; a head frame needs them spread in 2D");
}

MarkerLayout MarkerLayoutFromJson(const nlohmann::json& j, const std::string& source) {
  MarkerLayout layout;
  if (j.is_object() && j.contains("name")) {
    if (!j["name"].is_string()) throw Error(source + ": field 'name' must be a string");
    layout.name = j["name"].get<std::string>();
  }
  // capture's reader parses the markers; "anchor": "<landmark>" (where a marker was placed from) is
  // informative only, true marks the head-frame anchors.
  for (const MarkerSpec& spec : MarkerSpecsFromJson(j, source))
    layout.markers.push_back({spec.name, spec.is_anchor, spec.colour, spec.position_mm});
  layout.Validate(source);
  return layout;
}

nlohmann::json MarkerLayoutToJson(const MarkerLayout& layout) {
  nlohmann::json j;
  j["name"] = layout.name;
  j["markers"] = nlohmann::json::array();
  for (const auto& m : layout.markers)
    j["markers"].push_back({{"name", m.name},
                            {"anchor", m.anchor},
                            {"colour", m.colour},
                            {"position_mm", {m.position_mm.x(), m.position_mm.y(), m.position_mm.z()}}});
  return j;
}

MarkerLayout LoadTrackingLayout(const std::string& path) {
  return MarkerLayoutFromJson(ReadJsonFile(path, "marker layout"), path);
}

MarkerLayout LoadDefaultTrackingLayout() { return LoadTrackingLayout(AssetPath("markers/default_12.json")); }

}  // namespace facecap
