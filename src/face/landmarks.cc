#include "facecap/face/landmarks.h"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "facecap/core/error.h"
#include "facecap/core/file_io.h"
#include "facecap/core/json_file.h"

namespace facecap::face {

const Landmark& FaceLandmarks::Get(const std::string& name) const {
  auto it = by_name.find(name);
  if (it == by_name.end()) throw Error("face landmarks: no landmark named '" + name + "'");
  return it->second;
}

FaceLandmarks LoadLandmarks(const std::string& path) {
  const nlohmann::json j = ReadJsonFile(path, "landmark file");
  if (!j.is_object() || !j.contains("landmarks") || !j["landmarks"].is_object())
    throw Error(path + ": missing object 'landmarks'");
  if (j.contains("units") && j["units"] != "mm") throw Error(path + ": units must be \"mm\"");
  FaceLandmarks out;
  for (const auto& [name, value] : j["landmarks"].items()) {
    const std::string where = path + ": landmark '" + name + "'";
    if (!value.is_object() || !value.contains("position_mm")) throw Error(where + " has no field 'position_mm'");
    const auto& p = value["position_mm"];
    if (!p.is_array() || p.size() != 3) throw Error(where + ": 'position_mm' must be [x,y,z]");
    Landmark lm;
    for (int k = 0; k < 3; ++k) {
      if (!p[k].is_number()) throw Error(where + ": 'position_mm' must hold numbers");
      lm.position_mm[k] = p[k].get<float>();
      if (!std::isfinite(lm.position_mm[k])) throw Error(where + ": 'position_mm' is not finite");
    }
    if (value.contains("vertex")) {
      lm.vertex = JsonInt(value["vertex"], where + ": 'vertex'", -1);
    }
    out.by_name[name] = lm;
  }
  return out;
}

void SaveLandmarks(const FaceLandmarks& landmarks, const std::string& frame, const std::string& path) {
  nlohmann::ordered_json j;
  j["units"] = "mm";
  j["frame"] = frame;
  nlohmann::ordered_json all = nlohmann::ordered_json::object();
  for (const auto& [name, lm] : landmarks.by_name) {
    auto r = [](float v) { return std::round(v * 1000.0) / 1000.0; };
    all[name] = {{"position_mm", {r(lm.position_mm.x()), r(lm.position_mm.y()), r(lm.position_mm.z())}},
                 {"vertex", lm.vertex}};
  }
  j["landmarks"] = all;
  WriteFileAtomically(path, j.dump(2) + "\n");
}

}  // namespace facecap::face
