// The 52 ARKit blendshape channels (Apple's ARFaceAnchor.BlendShapeLocation names, as VMC "perfect
// sync", Live Link Face and most avatars use them), computed every frame from the solved face.
// The mapping (docs/perform.md, "ARKit channels") has two halves:
//  - what the muscle rig explains comes from the solved contractions and the jaw angle
//    (e.g. mouthSmileLeft = zygomatic_major_l, jawOpen = jaw angle / the jaw's upper bound);
//  - what it cannot explain comes from the tracked markers' residuals, target - solved vertex, in
//    the mesh frame (+X the subject's left, +Y up, +Z out of the face), scaled by a full-scale
//    displacement (e.g. jawLeft = the lower lip's residual sideways shift / 6 mm);
//  - eyes: blink / wide from the gap between upper and lower eyelid markers when the layout has
//    them (labels eyelid_upper_l / eyelid_lower_l, ...), else 0; eye look directions are 0.
// Every value is clamped to [0, 1]. "Left" is the subject's left, as in ARKit.
#pragma once

#include <Eigen/Core>
#include <array>
#include <optional>
#include <string>
#include <vector>

#include "facecap/face/face_model.h"
#include "facecap/perform/correspondences.h"
#include "facecap/perform/performance_pipeline.h"

namespace facecap::perform {

constexpr int kArkitChannelCount = 52;
using ArkitValues = std::array<double, kArkitChannelCount>;

// The 52 names in Apple's order (eyeBlinkLeft ... tongueOut).
const std::array<std::string, kArkitChannelCount>& ArkitChannelNames();
// Index of an ARKit name, matched ignoring case, '_' and '.', so "EyeBlinkLeft",
// "eye_blink_left" and "eyeBlinkLeft" all match, and side suffixes as ICT-FaceKit and Blender
// write them ("mouthSmile_L" = mouthSmileLeft, "browInnerUp_R" = browInnerUp); nullopt otherwise.
std::optional<int> ArkitChannelIndex(const std::string& name);
// Live Link Face's spelling: the first letter capitalised ("EyeBlinkLeft").
std::string LiveLinkName(const std::string& arkit_name);

// Full-scale displacements of the marker-driven channels (mm): a residual this large reads as 1.
struct ArkitMappingOptions {
  double lateral_full_mm = 6.0;        // mouthLeft/Right, jawLeft/Right
  double forward_full_mm = 5.0;        // jawForward
  double puff_full_mm = 4.0;           // cheekPuff (cheek markers pushed out of the face)
  double roll_full_mm = 3.0;           // mouthRollUpper/Lower (a lip pulled into the mouth)
  double shrug_full_mm = 3.0;          // mouthShrugUpper/Lower (a lip pushed up)
  double blink_closed_fraction = 0.2;  // eyelid gap / neutral gap at which eyeBlink reads 1
  double wide_open_fraction = 1.3;     // ... at which eyeWide reads 1
  // An upper-lid marker without a lower one (the 24-marker layout): the lid's drop below its rest
  // place (mesh -Y) at which eyeBlink reads 1, and its rise at which eyeWide reads 1 (mm).
  double lid_drop_full_mm = 8.0;
  double lid_rise_full_mm = 3.0;
  bool IsValid(std::string* error) const;
};

// One rule of the muscle half: channel = sum of weight * contraction over the terms.
struct ArkitMuscleTerm {
  std::string muscle;
  double weight = 1.0;
};

// The documented muscle half of the mapping, for the default rig's muscle names (a custom rig
// with other names leaves those channels at 0). Keyed by ARKit channel index.
const std::vector<std::pair<int, std::vector<ArkitMuscleTerm>>>& ArkitMuscleRules();

// Computes the 52 channels of each solved frame. Holds a reference to the face model.
class ArkitMapper {
 public:
  // `correspondences` pairs the pipeline's markers (layout order, by label) with mesh vertices.
  // Throws facecap::Error for invalid options or correspondences outside the mesh.
  ArkitMapper(const face::FaceModel& face, const Correspondences& correspondences, ArkitMappingOptions options = {});

  // The channels from the solved DOFs (muscles, then the jaw angle, rad) and the IK targets per
  // marker in mesh space (NaN = the marker was not used). Throws facecap::Error when the sizes
  // disagree with the face or the correspondences.
  ArkitValues Map(const Eigen::VectorXd& dofs, const std::vector<Eigen::Vector3d>& targets_mm) const;
  ArkitValues Map(const PerformedFrame& frame) const { return Map(frame.dofs, frame.targets_mm); }

  // Which channels this face and marker layout can drive (the rest stay 0), for the docs and UI.
  std::vector<std::string> DrivenChannels() const;
  bool has_eyelid_markers() const { return eyelid_[0][0] >= 0 || eyelid_[1][0] >= 0; }

 private:
  const face::FaceModel& face_;
  ArkitMappingOptions options_;
  std::vector<std::pair<int, std::vector<std::pair<int, double>>>> muscle_rules_;  // channel, (dof, w)
  std::vector<int> marker_vertex_;                                                 // per marker, -1 unpaired
  // Marker indices by role (-1 absent).
  int upper_lip_ = -1, lower_lip_ = -1, mouth_l_ = -1, mouth_r_ = -1, cheek_l_ = -1, cheek_r_ = -1;
  std::array<std::array<int, 2>, 2> eyelid_ = {{{-1, -1}, {-1, -1}}};  // [left/right][upper/lower]
};

}  // namespace facecap::perform
