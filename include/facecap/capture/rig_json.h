// StereoRig <-> JSON, as stored in take.json ("rig") and in synthetic truth files.
// Layout: {"left": {"width_px","height_px","fx_px","fy_px","cx_px","cy_px","dist":[k1,k2,p1,p2,k3]},
//          "right": {...}, "right_from_left": {"R": [9 numbers, row-major], "t_mm": [x,y,z]}}
#pragma once

#include <nlohmann/json.hpp>
#include <string>

#include "facecap/core/camera.h"

namespace facecap {

nlohmann::json IntrinsicsToJson(const CameraIntrinsics& intrinsics);
nlohmann::json RigidToJson(const Rigid3d& b_from_a);
nlohmann::json RigToJson(const StereoRig& rig);

// The inverses. `where` prefixes error messages ("take.json: rig.left"); a missing or mistyped
// field throws facecap::Error naming it ("take.json: rig.left.fx_px must be a number").
CameraIntrinsics IntrinsicsFromJson(const nlohmann::json& j, const std::string& where);
Rigid3d RigidFromJson(const nlohmann::json& j, const std::string& where);
StereoRig RigFromJson(const nlohmann::json& j, const std::string& where);

}  // namespace facecap
