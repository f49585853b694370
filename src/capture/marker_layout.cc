#include "facecap/capture/marker_layout.h"

#include <cmath>
#include <cstdio>
#include <limits>
#include <nlohmann/json.hpp>
#include <set>

#include "facecap/core/error.h"
#include "facecap/core/json_file.h"
#include "facecap/core/pick.h"

namespace facecap {

using nlohmann::json;

namespace {

Eigen::Vector3d ColourFromJson(const json& j, const std::string& where) {
  if (j.is_string()) return ParseMarkerColour(j.get<std::string>(), where);
  if (j.is_array() && j.size() == 3) {
    Eigen::Vector3d rgb;
    for (int i = 0; i < 3; ++i) {
      if (!j[i].is_number() || j[i].get<double>() < 0 || j[i].get<double>() > 255) {
        throw Error(where + ": colour components must be numbers in 0..255");
      }
      rgb[i] = j[i].get<double>();
    }
    return {rgb[2], rgb[1], rgb[0]};
  }
  throw Error(where + ": colour must be a name, \"#RRGGBB\" or [r, g, b]");
}

}  // namespace

Eigen::Vector3d ParseMarkerColour(const std::string& text, const std::string& where) {
  if (!text.empty() && text[0] == '[') {
    json j;
    try {
      j = json::parse(text);
    } catch (const json::parse_error&) {
      throw Error(where + ": colour '" + text + "' is not a valid [r, g, b] array");
    }
    return ColourFromJson(j, where);
  }
  if (text.size() == 7 && text[0] == '#') {
    unsigned r = 0, g = 0, b = 0;
    if (std::sscanf(text.c_str() + 1, "%02x%02x%02x", &r, &g, &b) == 3) return {double(b), double(g), double(r)};
    throw Error(where + ": colour '" + text + "' is not #RRGGBB");
  }
  // Reflectances of printed sticker colours, BGR.
  if (text == "blue") return {200, 90, 25};
  if (text == "green") return {60, 170, 40};
  if (text == "red") return {40, 40, 200};
  if (text == "yellow") return {30, 210, 225};
  if (text == "white") return {235, 235, 235};
  if (text == "black") return {20, 20, 20};
  throw Error(where + ": unknown colour '" + text +
              "' (expected blue, green, red, yellow, white, black, #RRGGBB or [r, g, b])");
}

std::vector<MarkerSpec> MarkerSpecsFromJson(const json& j, const std::string& path) {
  if (!j.is_object() || !j.contains("markers") || !j["markers"].is_array()) {
    throw Error(path + ": expected an object with a 'markers' array");
  }
  // Positions are in mm unless "units" says cm or m (a layout measured by hand).
  double mm_per_unit = 1;
  if (j.contains("units")) {
    const json& units = j["units"];
    const std::string text = units.is_string() ? units.get<std::string>() : units.dump();
    if (text == "cm")
      mm_per_unit = 10;
    else if (text == "m")
      mm_per_unit = 1000;
    else if (text != "mm")
      throw Error(path + ": units '" + text + "' (expected mm, cm or m)");
  }
  std::vector<MarkerSpec> markers;
  std::set<std::string> names;
  for (size_t i = 0; i < j["markers"].size(); ++i) {
    const json& m = j["markers"][i];
    const std::string where = path + ": markers[" + std::to_string(i) + "]";
    if (!m.is_object()) throw Error(where + " must be an object");
    MarkerSpec spec;
    if (!m.contains("name") || !m["name"].is_string() || m["name"].get<std::string>().empty()) {
      throw Error(where + ".name must be a non-empty string");
    }
    spec.name = m["name"].get<std::string>();
    if (!names.insert(spec.name).second) throw Error(where + ": duplicate marker name '" + spec.name + "'");
    if (m.contains("anchor")) {
      if (m["anchor"].is_boolean()) {
        spec.is_anchor = m["anchor"].get<bool>();
      } else if (m["anchor"].is_string()) {
        spec.anchor = m["anchor"].get<std::string>();
      } else {
        throw Error(where + ".anchor must be true/false or a landmark name");
      }
    }
    if (m.contains("colour")) {
      spec.colour_bgr = ColourFromJson(m["colour"], where + ".colour");
      spec.colour = m["colour"].is_string() ? m["colour"].get<std::string>() : m["colour"].dump();
    }
    if (!m.contains("position_mm") || !m["position_mm"].is_array() || m["position_mm"].size() != 3) {
      throw Error(where + ".position_mm must be 3 numbers");
    }
    for (int k = 0; k < 3; ++k) {
      const json& v = m["position_mm"][k];
      if (!v.is_number() || !std::isfinite(v.get<double>())) throw Error(where + ".position_mm must be 3 numbers");
      spec.position_mm[k] = v.get<double>() * mm_per_unit;
    }
    markers.push_back(spec);
  }
  if (markers.empty()) throw Error(path + ": the 'markers' array is empty");
  return markers;
}

std::vector<MarkerSpec> LoadMarkerLayout(const std::string& path) {
  return MarkerSpecsFromJson(ReadJsonFile(path, "marker layout"), path);
}

double SnapMarkersToMesh(const Mesh& mesh, std::vector<MarkerSpec>* markers) {
  if (mesh.positions_mm.empty()) throw Error("SnapMarkersToMesh: the mesh has no vertices");
  double worst = 0;
  for (MarkerSpec& m : *markers) {
    double best = std::numeric_limits<double>::infinity();
    for (int v = 0; v < mesh.VertexCount(); ++v) {
      const double d = (mesh.positions_mm[v].cast<double>() - m.position_mm).squaredNorm();
      if (d < best) {
        best = d;
        m.vertex = v;
      }
    }
    worst = std::max(worst, std::sqrt(best));
  }
  return worst;
}

std::vector<MarkerSpec> DefaultMarkerLayoutFor(const Mesh& mesh) {
  if (mesh.positions_mm.empty()) throw Error("DefaultMarkerLayoutFor: the mesh has no vertices");
  const Bounds b = ComputeBounds(mesh.positions_mm);
  // (name, fraction of the width from the centre (+ = subject's left, +X), fraction of the height
  // from the centre (+ = up)). Proportions of an average adult face.
  struct Spot {
    const char* name;
    double fx, fy;
  };
  const Spot spots[] = {{"forehead", 0.0, 0.34},   {"brow_l", 0.17, 0.22},    {"brow_r", -0.17, 0.22},
                        {"cheek_l", 0.26, -0.06},  {"cheek_r", -0.26, -0.06}, {"nose_tip", 0.0, -0.04},
                        {"mouth_l", 0.13, -0.22},  {"mouth_r", -0.13, -0.22}, {"lip_upper", 0.0, -0.17},
                        {"lip_lower", 0.0, -0.27}, {"chin", 0.0, -0.37},      {"jaw_l", 0.3, -0.26}};
  std::vector<MarkerSpec> markers;
  const Eigen::Vector3f size = b.Size(), centre = b.Centre();
  for (const Spot& s : spots) {
    const Eigen::Vector3f origin(centre.x() + static_cast<float>(s.fx) * size.x(),
                                 centre.y() + static_cast<float>(s.fy) * size.y(), b.max.z() + 100.f);
    const auto hit = PickVertex(mesh.positions_mm, mesh.triangles, origin, Eigen::Vector3f(0, 0, -1));
    if (!hit) throw Error(std::string("DefaultMarkerLayoutFor: no surface under marker '") + s.name + "'");
    MarkerSpec m;
    m.name = s.name;
    m.anchor = s.name;
    m.position_mm = hit->point_mm.cast<double>();
    markers.push_back(m);
  }
  SnapMarkersToMesh(mesh, &markers);
  return markers;
}

}  // namespace facecap
