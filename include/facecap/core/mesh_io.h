// Loading and saving meshes (OBJ, PLY, OFF, STL through OpenMesh).
#pragma once

#include <string>

#include "facecap/core/mesh.h"

namespace facecap {

// How a loaded mesh's coordinates are turned into millimetres.
enum class MeshUnits { kAuto, kMillimetres, kCentimetres, kMetres };

struct MeshLoadOptions {
  MeshUnits units = MeshUnits::kAuto;  // kAuto guesses from the bounding box size
  double extra_scale = 1.0;            // applied after the unit conversion; must be > 0
};

// What LoadMesh found, for the log and the UI.
struct MeshLoadReport {
  std::string path;
  MeshUnits units_detected = MeshUnits::kMillimetres;  // the units applied
  double scale_to_mm = 1.0;
  int quads_split = 0;    // polygons with more than 3 corners, fanned into triangles
  int faces_dropped = 0;  // faces of the file the mesh could not hold (non-manifold, repeated corner)
  Bounds bounds_mm;       // after scaling
};

// Loads a mesh; polygons are triangulated. Throws facecap::Error naming the file for a missing
// file, an unreadable or corrupt file, zero faces, a NaN/Inf coordinate, faces referring to
// vertices that do not exist (with their count and the first line), or header counts that are
// malformed, beyond the limits (50 M vertices, 100 M faces) or larger than the file can hold;
// nothing is allocated for such counts.
Mesh LoadMesh(const std::string& path, const MeshLoadOptions& options = {}, MeshLoadReport* report = nullptr);

// Writes an OBJ (vertices, then 1-based triangles). Throws facecap::Error when the file cannot be
// written completely (missing folder, full disk). Writes to a temporary file and renames it, so an
// existing file is never left half-written.
void SaveObj(const Mesh& mesh, const std::string& path);
// Same, with other positions (a deformed frame) and the mesh's triangles.
void SaveObj(const std::vector<Eigen::Vector3f>& positions_mm, const std::vector<Eigen::Vector3i>& triangles,
             const std::string& path);

const char* MeshUnitsName(MeshUnits units);

}  // namespace facecap
