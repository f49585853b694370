// The default rig for a face with the default landmarks: 17 muscles in anatomically based places
// plus the jaw (docs/face.md lists them and why these 17). Written to assets/rigs/default_rig.json
// by `facecap make-face --rig`.
#pragma once

#include "facecap/core/mesh.h"
#include "facecap/face/landmarks.h"
#include "facecap/face/muscle_rig.h"

namespace facecap::face {

// Places the muscles from the landmarks (points on the skin are found by casting rays at the mesh
// from the front; bone points lie a few mm beneath the skin). Needs the landmarks the default
// face generator writes (forehead, brow_inner_l, mouth_l, eyeball_centre_l, jaw_hinge_l, ...);
// throws facecap::Error naming a missing landmark or a feature the rays cannot find on the mesh.
MuscleRig MakeDefaultRig(const Mesh& face, const FaceLandmarks& landmarks);

}  // namespace facecap::face
