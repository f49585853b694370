// Fitting a carried rig's static spheres (the eyeballs) to the target mesh. A warped sphere keeps
// its centre, but its radius comes from the target's geometry: it pins the target's own eyeball,
// a connected part wholly near the warped sphere, and the skin resting on it (within a margin), as
// the default rig does; where the target has no eyeball it pins nothing. Warped blindly, a sphere
// cuts whatever skin it happens to reach, and a pinned vertex beside a moving one shears their
// triangles: on ../shared/meshes/ict_neutral.obj (one connected skin, no eyeballs) it pinned 455
// eyelid and crease vertices and folded up to 6 triangles per expression.
#pragma once

#include <vector>

#include "facecap/core/mesh.h"
#include "facecap/face/muscle_rig.h"

namespace facecap::perform {

struct StaticSphereFitOptions {
  double reach = 1.25;     // a part counts as the sphere's when wholly within reach x the warped radius
  double margin_mm = 0.3;  // radius = the eyeball's farthest vertex + this (no eyeball: nearest skin - this)
  bool IsValid(std::string* error) const;
};

// What happened to one sphere.
struct StaticSphereFit {
  std::string name;
  double warped_radius_mm = 0;
  double radius_mm = 0;     // the fitted radius
  int pinned_vertices = 0;  // vertices of the target inside the fitted sphere
  int pinned_parts = 0;     // connected parts they make up (0: the target has no eyeball there)
};

// Sets each static sphere's radius on `target` (see above); the centres are kept. Throws
// facecap::Error for an empty mesh, a triangle naming a missing vertex, or invalid options.
std::vector<StaticSphereFit> FitStaticSpheresToMesh(face::MuscleRig* rig, const Mesh& target,
                                                    const StaticSphereFitOptions& options = {});

// Connected part (component) of each vertex, labelled 0..parts-1 by the triangles' edges.
std::vector<int> ConnectedParts(const Mesh& mesh, int* parts = nullptr);

}  // namespace facecap::perform
