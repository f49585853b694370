// Characters with their own blendshapes in and out (perform/character.h): a glTF 2.0 binary with
// named morph targets (mesh.extras.targetNames, as Blender writes them), or a neutral OBJ and one
// OBJ per shape; and the driven character written back as a .glb with its own targets and one
// animated weights channel (a few floats a frame) plus the head's motion on the node.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <string>
#include <vector>

#include "facecap/io/gltf_export.h"
#include "facecap/perform/character.h"

namespace facecap::io {

bool IsCharacterGlbPath(const std::string& path);  // ends in .glb (any case)

// The first mesh's first primitive and its morph targets, in mm. Throws facecap::Error naming the
// file for an unreadable file, a mesh without morph targets, missing, empty or duplicate target
// names.
perform::Character LoadCharacterGlb(const std::string& path, double units_per_mm = 0.001);

// A neutral OBJ and shape OBJs (same vertex count and order); a shape's name is its file name
// without the extension. Units: the neutral's (detected or given), applied to every shape. Throws
// facecap::Error naming the file for a vertex count that differs, no shapes, or duplicate names.
perform::Character LoadCharacterObjs(const std::string& neutral_obj, const std::vector<std::string>& shape_objs);

// Shapes given as a comma-separated list of OBJ files or a folder (every .obj in it, sorted).
std::vector<std::string> ListShapeObjs(const std::string& files_or_folder);

struct CharacterAnimation {
  std::vector<double> times_s;                        // increasing
  std::vector<std::vector<double>> weights;           // per frame, one per target
  std::vector<Eigen::Quaternionf> head_rotations;     // empty or one per frame
  std::vector<Eigen::Vector3f> head_translations_mm;  // empty or one per frame
};

// Writes atomically. Throws facecap::Error for mismatched sizes, non-increasing times, NaN weights
// or an unwritable file.
GltfExportReport ExportCharacterGlb(const perform::Character& character, const CharacterAnimation& animation,
                                    const std::string& path, double units_per_mm = 0.001);

}  // namespace facecap::io
