// Harder, varied synthetic takes for the tracker (issue 11), built on the capture module's virtual
// subject: other head shapes and sizes, stickers placed up to 10 mm off the layout, expressions
// (brows, smile, jaw), a skin-coloured hand crossing any part of the face for 5-30 frames, fast
// head turns (up to 2.5 rad/s, +-35 deg), light drifting +-40 % with a colour cast, sensor noise up
// to sigma 5 and motion blur. The tracker is given the nominal layout (default-12), as a user would
// write it from rough measurements. Deterministic in (kind, seed).
#pragma once

#include <cstdint>
#include <memory>
#include <string>

#include "facecap/capture/synthetic_subject.h"
#include "facecap/tracking/marker_layout.h"

namespace facecap {

enum class HardTakeKind {
  kClean,               // head turning +-14 deg, smile, brows, jaw; noise sigma 2
  kHand,                // ... and a hand crossing part of the face for 5-30 frames
  kFastLightNoiseHand,  // turns up to 2.5 rad/s and +-35 deg, light +-40 % with a cast, noise 4-5,
                        // motion blur, and the hand
  kLight,               // the clean take's motion, faster, under light ramping +-40 % with a cast of
                        // 10-15 % in a random direction (green too); noise sigma 3
};
const char* HardTakeKindName(HardTakeKind kind);  // "clean", "hand", "fast-light-noise-hand", "light"

struct HardTake {
  std::string description;  // what the seed chose (head, hand path, ...)
  std::shared_ptr<const SyntheticSubject> subject;
  MarkerLayout layout;  // what the tracker is given (the nominal layout)
  int frames = 0;
};

// Throws facecap::Error when the default layout cannot be read.
HardTake MakeHardTake(HardTakeKind kind, uint64_t seed, int frames = 120);

// Procedural expressions on `rest` (mesh frame): brows raised, a smile pulling the mouth corners
// out and up, the jaw opening (skin below the mouth turning about a hinge), each a smooth
// function of time with peaks of ~4 / ~6 / ~0.2 rad. Marker positions (by name: brow_l/r,
// mouth_l/r, upper_lip, lower_lip) place the handles; missing names leave that part still.
DeformationFn ProceduralExpressions(const Mesh& rest, const std::vector<MarkerSpec>& markers, double speed = 1);

}  // namespace facecap
