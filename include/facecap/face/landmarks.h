// Named landmarks of a face mesh (nose tip, eye corners, mouth corners, ...), in mesh mm.
// The default rig and marker layout are placed from these; assets/faces/default_face_landmarks.json.
#pragma once

#include <Eigen/Core>
#include <map>
#include <string>

namespace facecap::face {

// One landmark: a point in mesh coordinates (mm). `vertex` is the mesh vertex it sits on, or -1
// for an interior point (the jaw hinges lie inside the head).
struct Landmark {
  Eigen::Vector3f position_mm = Eigen::Vector3f::Zero();
  int vertex = -1;
};

// Landmarks by name (suffix _l = the subject's left = +X, _r = -X).
struct FaceLandmarks {
  std::map<std::string, Landmark> by_name;

  bool Has(const std::string& name) const { return by_name.count(name) > 0; }
  // Throws facecap::Error naming the missing landmark.
  const Landmark& Get(const std::string& name) const;
  const Eigen::Vector3f& Position(const std::string& name) const { return Get(name).position_mm; }
};

// JSON: {"units":"mm","frame":"...","landmarks":{"nose_tip":{"position_mm":[x,y,z],"vertex":i},...}}.
// Throws facecap::Error naming the file and the landmark/field that is missing or malformed.
FaceLandmarks LoadLandmarks(const std::string& path);
// Writes the JSON above; throws facecap::Error when the file cannot be written.
void SaveLandmarks(const FaceLandmarks& landmarks, const std::string& frame, const std::string& path);

}  // namespace facecap::face
