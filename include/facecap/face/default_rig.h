// The rigs for a face with the default landmarks (docs/face.md argues every muscle):
//  - the paper's: 17 muscles in anatomically based places plus the jaw (assets/rigs/paper_17.json);
//  - the default: those 17 plus the 20 that real expressions need (issue 12: the orbicularis oris
//    in parts, mentalis, depressor labii inferioris, levator labii superioris alaeque nasi,
//    buccinator, cheek puff, procerus, the eyelids, the jaw's sideways and forward glides) and the
//    jaw's full range (assets/rigs/default_rig.json, written by `facecap make-face --rig`).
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
// Session 8 (issue 12) options, off by default (the default rig stays as committed): the
// commissures' jaw weight (Jaw::corner_weight at the mouth_l / mouth_r landmarks; < 0 = off) and the
// lips' seal over an open jaw (a jaw arc, `orbicularis_oris_seal`, appended after the 43).
// Session 9: the medial frontalis on a mobile galea (on by default: the committed rig); false gives
// sessions 6-8's sheet (a fixed origin line 56 mm above the brow), for comparisons.
struct DefaultRigOptions {
  double commissure_weight = -1.0;
  bool lip_seal = false;
  bool frontalis_on_galea = true;
};
MuscleRig MakeDefaultRig(const Mesh& face, const FaceLandmarks& landmarks, const DefaultRigOptions& options);
// The paper's 17 muscles and the jaw (to 20 deg); same errors.
MuscleRig MakePaperRig(const Mesh& face, const FaceLandmarks& landmarks);

}  // namespace facecap::face
