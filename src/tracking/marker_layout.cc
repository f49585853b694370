#include "facecap/tracking/marker_layout.h"

#include <Eigen/Dense>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>

#include "facecap/core/error.h"

namespace facecap {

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
  if (!j.is_object()) throw Error(source + ": a marker layout must be a JSON object");
  MarkerLayout layout;
  layout.name = j.value("name", "");
  if (!j.contains("markers") || !j["markers"].is_array())
    throw Error(source + ": missing \"markers\" array");
  int index = 0;
  for (const auto& m : j["markers"]) {
    const std::string where = source + ": markers[" + std::to_string(index++) + "]";
    if (!m.is_object()) throw Error(where + " is not an object");
    LayoutMarker lm;
    if (!m.contains("name") || !m["name"].is_string()) throw Error(where + " has no \"name\" string");
    lm.name = m["name"].get<std::string>();
    if (m.contains("anchor")) {
      // true/false marks head anchors; a string (the landmark a marker was placed from, in the
      // capture module's files) is informative only.
      if (m["anchor"].is_boolean()) lm.anchor = m["anchor"].get<bool>();
      else if (!m["anchor"].is_string())
        throw Error(where + " (" + lm.name + "): \"anchor\" must be true or false");
    }
    if (m.contains("colour")) {
      if (!m["colour"].is_string()) throw Error(where + " (" + lm.name + "): \"colour\" must be a string");
      lm.colour = m["colour"].get<std::string>();
    }
    if (!m.contains("position_mm") || !m["position_mm"].is_array() || m["position_mm"].size() != 3)
      throw Error(where + " (" + lm.name + "): \"position_mm\" must be [x, y, z]");
    for (int k = 0; k < 3; ++k) {
      if (!m["position_mm"][k].is_number())
        throw Error(where + " (" + lm.name + "): \"position_mm\" must hold numbers");
      lm.position_mm[k] = m["position_mm"][k].get<double>();
    }
    layout.markers.push_back(lm);
  }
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
  std::ifstream in(path);
  if (!in) throw Error(path + ": cannot open marker layout");
  nlohmann::json j;
  try {
    in >> j;
  } catch (const nlohmann::json::exception& e) {
    throw Error(path + ": not valid JSON (" + e.what() + ")");
  }
  return MarkerLayoutFromJson(j, path);
}

MarkerLayout LoadDefaultTrackingLayout() {
  return LoadTrackingLayout(std::string(FACECAP_ASSETS_DIR) + "/markers/default_12.json");
}

}  // namespace facecap
