// The project's own default human face, built procedurally (no third-party mesh is shipped).
// `facecap make-face` writes it to assets/faces/default_face.obj plus its landmarks.
#pragma once

#include <vector>

#include "facecap/core/mesh.h"
#include "facecap/face/landmarks.h"

namespace facecap::face {

// Resolution of the generated face. The skin is a (columns x rows) grid wrapped around the head
// (cut to a mask outline, with eye openings and a mouth slit); each eyeball is a UV sphere.
struct FaceGeneratorOptions {
  int columns = 129;          // samples around the head, ear side to ear side (made odd)
  int rows = 124;             // samples from the neck up to the hairline
  int eyeball_rings = 26;     // latitude rings per eyeball (pole at the cornea)
  int eyeball_segments = 32;  // longitude segments per eyeball
  // Throws facecap::Error when a count is too small to build the features (or absurdly large).
  void Check() const;
};

// What each vertex belongs to, so later stages (jaw weights, tissue, overlays) can tell them apart.
enum class FaceRegion : unsigned char { kSkin = 0, kEyeballLeft = 1, kEyeballRight = 2 };

// A generated face: the mesh (mm, +Y up, +Z out of the face, origin near the head's centre),
// a region label per vertex, its landmarks, and the mouth slit's vertices (upper/lower copies).
struct GeneratedFace {
  Mesh mesh;
  std::vector<FaceRegion> regions;  // one per vertex
  FaceLandmarks landmarks;
  std::vector<int> upper_lip_slit_vertices;  // the slit's upper edge, left to right (-X to +X)
  std::vector<int> lower_lip_slit_vertices;  // the slit's lower edge, left to right
};

// Builds the default face: forehead, brow ridge, eye sockets with eyeballs behind open lids,
// nose, cheeks, lips with an open mouth slit, chin, jaw and the front of the neck. The skin is a
// manifold sheet with boundaries only at its rim, the two eye openings and the mouth slit; the
// eyeballs are closed spheres. All triangles are counter-clockwise seen from outside.
GeneratedFace GenerateDefaultFace(const FaceGeneratorOptions& options = {});

}  // namespace facecap::face
