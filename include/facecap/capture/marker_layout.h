// Sticker markers on the face: names, colours and where they sit on the mesh.
// File format (assets/markers/default_12.json, written by the face engineer):
//   {"markers": [{"name": "brow_l", "anchor": false, "colour": "blue",
//                 "position_mm": [x, y, z]}, ...]}
// "anchor" is true/false (rigid head-frame marker or not) or a landmark name.
// position_mm is in the face mesh frame; each marker is snapped to the nearest mesh vertex.
// "colour" is a name (blue, green, red, yellow, white, black), "#RRGGBB", or [r, g, b] (0..255).
#pragma once

#include <Eigen/Core>
#include <nlohmann/json_fwd.hpp>
#include <string>
#include <vector>

#include "facecap/core/mesh.h"

namespace facecap {

struct MarkerSpec {
  std::string name;
  std::string anchor;                                     // landmark it was placed from, when "anchor" is a name
  bool is_anchor = false;                                 // "anchor": true = a rigid marker (head-pose reference)
  std::string colour = "blue";                            // as written in the file (a name, "#RRGGBB" or "[r, g, b]")
  Eigen::Vector3d colour_bgr{200, 90, 25};                // printed sticker colour, 0..255 reflectance
  Eigen::Vector3d position_mm = Eigen::Vector3d::Zero();  // mesh frame, before snapping
  int vertex = -1;                                        // mesh vertex it sits on, after SnapMarkersToMesh
};

// Parses a colour as described above; throws facecap::Error naming `where` when malformed.
Eigen::Vector3d ParseMarkerColour(const std::string& text_or_json, const std::string& where);

// Parses a layout's JSON: the one reader of the format (tracking's MarkerLayout is built on it).
// Throws facecap::Error naming `source`, the marker index and field
// ("default_12.json: markers[3].position_mm must be 3 numbers"), or duplicate names. Positions
// are in mm unless the layout's "units" is "cm" or "m" (other units are refused).
std::vector<MarkerSpec> MarkerSpecsFromJson(const nlohmann::json& layout, const std::string& source);
// Reads and parses a layout file, with the errors above (or the file's JSON error).
std::vector<MarkerSpec> LoadMarkerLayout(const std::string& path);
// Sets each marker's vertex to the mesh vertex nearest its position_mm and returns the largest
// snapping distance (mm). Throws facecap::Error for an empty mesh.
double SnapMarkersToMesh(const Mesh& mesh, std::vector<MarkerSpec>* markers);

// A 12-marker layout for any face mesh facing +Z (+Y up) without a layout file: forehead, brows,
// cheeks, nose tip, lip corners, upper/lower lip and chin, found by casting rays along -Z at fixed
// fractions of the mesh's bounding box. Markers are snapped. Throws facecap::Error when a ray
// misses the mesh.
std::vector<MarkerSpec> DefaultMarkerLayoutFor(const Mesh& mesh);

}  // namespace facecap
