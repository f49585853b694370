// Carrying a muscle rig onto another face mesh (issue 7, sec. 6.1 "the same mapping"): an RBF fitted
// to landmark pairs (source mesh -> target mesh) warps every point of the rig (bones, insertions,
// sphincter centres and axes, jaw hinge, mouth and neck points; face::WarpRig), so a new character is
// driven without re-rigging by hand. The landmark pairs are given, or found automatically for two
// face meshes facing +Z (+Y up): the nose tip (the front-most point), a scale from the width of the
// face's front at several heights, then a grid of rays cast along -Z around the nose tip, at the
// same offsets (scaled) on both meshes.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "facecap/core/mesh.h"
#include "facecap/face/muscle_rig.h"
#include "facecap/perform/rbf.h"

namespace facecap::perform {

struct LandmarkPairOptions {
  double grid_step_mm = 15.0;    // ray spacing on the source mesh
  double half_width_mm = 48.0;   // grid extent either side of the nose tip (source mm)
  double above_nose_mm = 65.0;   // grid extent above ...
  double below_nose_mm = 80.0;   // ... and below the nose tip
  double front_depth_mm = 60.0;  // depth behind the nose tip that counts as "the front"
  bool IsValid(std::string* error) const;
};

struct LandmarkPairs {
  std::vector<Eigen::Vector3d> source_mm, target_mm;
  double scale = 1.0;  // target size / source size
  Eigen::Vector3d source_nose_mm = Eigen::Vector3d::Zero(), target_nose_mm = Eigen::Vector3d::Zero();
};

// Finds corresponding surface points on two face meshes (see above). Throws facecap::Error for an
// empty mesh or when fewer than 8 rays hit both meshes.
LandmarkPairs FindLandmarkPairs(const Mesh& source, const Mesh& target, const LandmarkPairOptions& options = {});

// The rig warped by an RBF fitted to the pairs (FitRbf's errors for degenerate pairs).
face::MuscleRig TransferRig(const face::MuscleRig& rig, const std::vector<Eigen::Vector3d>& source_mm,
                            const std::vector<Eigen::Vector3d>& target_mm, const RbfOptions& options = {},
                            RbfFitSummary* summary = nullptr);

// FindLandmarkPairs + TransferRig, with a little smoothing (the two faces' features never agree
// exactly), then the static spheres fitted to the target (FitStaticSpheresToMesh).
face::MuscleRig TransferRigToMesh(const face::MuscleRig& rig, const Mesh& source, const Mesh& target,
                                  LandmarkPairs* pairs = nullptr);

}  // namespace facecap::perform
