#include "facecap/capture/rig_json.h"

#include <cmath>

#include "facecap/core/error.h"

namespace facecap {
namespace {

using nlohmann::json;

double NumberField(const json& j, const char* key, const std::string& where) {
  if (!j.is_object()) throw Error(where + " must be an object");
  const auto it = j.find(key);
  if (it == j.end()) throw Error(where + "." + key + " is missing");
  if (!it->is_number()) throw Error(where + "." + key + " must be a number");
  const double v = it->get<double>();
  if (!std::isfinite(v)) throw Error(where + "." + key + " is not finite");
  return v;
}

std::vector<double> NumberArray(const json& j, const char* key, size_t n, const std::string& where) {
  if (!j.is_object()) throw Error(where + " must be an object");
  const auto it = j.find(key);
  if (it == j.end()) throw Error(where + "." + key + " is missing");
  if (!it->is_array() || it->size() != n) {
    throw Error(where + "." + key + " must be an array of " + std::to_string(n) + " numbers");
  }
  std::vector<double> out;
  for (size_t i = 0; i < n; ++i) {
    if (!(*it)[i].is_number()) {
      throw Error(where + "." + key + "[" + std::to_string(i) + "] must be a number");
    }
    out.push_back((*it)[i].get<double>());
  }
  return out;
}

}  // namespace

json IntrinsicsToJson(const CameraIntrinsics& c) {
  return {{"width_px", c.width_px},
          {"height_px", c.height_px},
          {"fx_px", c.fx_px},
          {"fy_px", c.fy_px},
          {"cx_px", c.cx_px},
          {"cy_px", c.cy_px},
          {"dist", {c.dist[0], c.dist[1], c.dist[2], c.dist[3], c.dist[4]}}};
}

json RigidToJson(const Rigid3d& b_from_a) {
  json r = json::array();
  for (int i = 0; i < 3; ++i)
    for (int k = 0; k < 3; ++k) r.push_back(b_from_a.R(i, k));
  return {{"R", r}, {"t_mm", {b_from_a.t_mm.x(), b_from_a.t_mm.y(), b_from_a.t_mm.z()}}};
}

json RigToJson(const StereoRig& rig) {
  return {{"left", IntrinsicsToJson(rig.left)},
          {"right", IntrinsicsToJson(rig.right)},
          {"right_from_left", RigidToJson(rig.right_from_left)}};
}

CameraIntrinsics IntrinsicsFromJson(const json& j, const std::string& where) {
  CameraIntrinsics c;
  // Whole pixel counts in [1, 65536]: a cast of 1e30 to int would be undefined behaviour.
  for (const char* key : {"width_px", "height_px"}) {
    const double v = NumberField(j, key, where);
    if (!(v >= 1 && v <= 65536) || v != static_cast<double>(static_cast<int>(v)))
      throw Error(where + "." + key + ": must be a whole number of pixels in [1, 65536]");
  }
  c.width_px = static_cast<int>(NumberField(j, "width_px", where));
  c.height_px = static_cast<int>(NumberField(j, "height_px", where));
  c.fx_px = NumberField(j, "fx_px", where);
  c.fy_px = NumberField(j, "fy_px", where);
  c.cx_px = NumberField(j, "cx_px", where);
  c.cy_px = NumberField(j, "cy_px", where);
  const std::vector<double> d = NumberArray(j, "dist", 5, where);
  for (int i = 0; i < 5; ++i) c.dist[i] = d[i];
  if (!c.IsValid()) throw Error(where + ": intrinsics are invalid (size or focal length)");
  return c;
}

Rigid3d RigidFromJson(const json& j, const std::string& where) {
  const std::vector<double> r = NumberArray(j, "R", 9, where);
  const std::vector<double> t = NumberArray(j, "t_mm", 3, where);
  Rigid3d out;
  for (int i = 0; i < 3; ++i)
    for (int k = 0; k < 3; ++k) out.R(i, k) = r[3 * i + k];
  out.t_mm = Eigen::Vector3d(t[0], t[1], t[2]);
  const double orth = (out.R.transpose() * out.R - Eigen::Matrix3d::Identity()).norm();
  if (!(orth < 1e-6) || !(out.R.determinant() > 0)) {
    throw Error(where + ".R is not a rotation matrix");
  }
  return out;
}

StereoRig RigFromJson(const json& j, const std::string& where) {
  if (!j.is_object()) throw Error(where + " must be an object");
  for (const char* key : {"left", "right", "right_from_left"}) {
    if (!j.contains(key)) throw Error(where + "." + key + " is missing");
  }
  StereoRig rig;
  rig.left = IntrinsicsFromJson(j["left"], where + ".left");
  rig.right = IntrinsicsFromJson(j["right"], where + ".right");
  rig.right_from_left = RigidFromJson(j["right_from_left"], where + ".right_from_left");
  return rig;
}

}  // namespace facecap
