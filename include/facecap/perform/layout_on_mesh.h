// A marker layout's canonical positions on a given face mesh, for auto-suggesting correspondences
// (sec. 6.1): as written when the mesh is the layout's own face (the default face), else carried
// from the default face onto the mesh by the same landmark-pair RBF that carries the muscle rig.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "facecap/core/mesh.h"
#include "facecap/perform/correspondences.h"
#include "facecap/tracking/marker_layout.h"

namespace facecap::perform {

// Canonical positions (mesh frame, mm), one per layout marker. `layout_face` is the mesh the
// layout was written for (the default face). Throws facecap::Error when the landmark pairs fail.
std::vector<Eigen::Vector3d> LayoutPositionsOnMesh(const MarkerLayout& layout, const Mesh& mesh,
                                                   const Mesh& layout_face, bool mesh_is_layout_face);

// Auto-suggest for markers named `marker_names` (e.g. a marker file's labels) with neutral
// positions in the head frame: anchors and canonical positions come from the layout by name; a
// name the layout lacks gets a nearest vertex but does not steer the alignment. Throws
// facecap::Error when fewer than 3 of the layout's anchors are among the names.
CorrespondenceSuggestion SuggestFromLayout(const MarkerLayout& layout, const std::vector<std::string>& marker_names,
                                           const std::vector<Eigen::Vector3d>& neutral_in_head_mm, const Mesh& mesh,
                                           const Mesh& layout_face, bool mesh_is_layout_face);

}  // namespace facecap::perform
