// The head's local coordinate frame from the anchor markers (paper, sec. 4, "Head Local
// Coordinate Frame"), two ways:
//
// 1. The paper's construction from four anchors a1..a4:
//      r1 = (a2 - a4) / |a2 - a4|,   r3 = r1 x (a3 - a1) / |a3 - a1|,   r2 = r1 x r3,
//    origin = the anchors' centre. We order a1 = nose_base (below the nose), a2 = eye_outer_l
//    (subject's left), a3 = forehead, a4 = eye_outer_r, so r1 points to the subject's left (+X)
//    and a3 - a1 points up. Two corrections keep R a rotation: r3 is normalised (a3 - a1 is not
//    exactly orthogonal to r1 on a real face), and r2 = r3 x r1 (the paper's r1 x r3 gives
//    det R = -1, a reflection). The frame then matches the mesh frame: +X left, +Y up, +Z out.
// 2. The default: a least-squares rigid fit (Kabsch 1976 / Horn 1987) of all anchors to their
//    neutral positions in the head frame. It uses every anchor, tolerates one missing anchor
//    (>= 3 remain), and measures how far each anchor slides relative to the others.
#pragma once

#include <Eigen/Core>
#include <array>
#include <optional>
#include <string>
#include <vector>

#include "facecap/core/camera.h"
#include "facecap/tracking/marker_layout.h"

namespace facecap {

enum class HeadFrameMethod { kPaperAnchors, kRigidFit };
const char* HeadFrameMethodName(HeadFrameMethod method);           // "paper", "rigid"
HeadFrameMethod HeadFrameMethodFromName(const std::string& name);  // throws facecap::Error

// The paper's frame: camera_from_head with R = (r1 r2 r3) and t = centre of the four anchors
// (all in the camera frame, mm). nullopt when a2 = a4, a3 = a1 or a3 - a1 is parallel to r1.
std::optional<Rigid3d> HeadFrameFromFourAnchors(const Eigen::Vector3d& a1, const Eigen::Vector3d& a2,
                                                const Eigen::Vector3d& a3, const Eigen::Vector3d& a4);

// Layout indices {a1, a2, a3, a4} for the paper's construction: by name (nose_base, eye_outer_l,
// forehead, eye_outer_r) when present, else from the anchors' canonical positions (a2/a4 the
// widest pair in X, a2 at +X; a3 the higher, a1 the lower of the other two). nullopt unless the
// layout has exactly four anchors.
std::optional<std::array<int, 4>> PaperAnchorOrder(const MarkerLayout& layout);

// Least-squares rigid transform b_from_a minimising sum |b_i - (R a_i + t)|^2 (Kabsch/Horn via
// SVD, with the reflection fix). nullopt for fewer than 3 pairs or (nearly) collinear points.
// Throws facecap::Error when the two lists differ in length.
struct RigidFit {
  Rigid3d b_from_a;
  std::vector<double> residuals_mm;  // |b_i - T a_i| per pair
  double rms_mm = 0;
};
std::optional<RigidFit> FitRigid(const std::vector<Eigen::Vector3d>& points_a,
                                 const std::vector<Eigen::Vector3d>& points_b);

// One frame's head pose from the anchors seen now.
struct HeadPose {
  Rigid3d camera_from_head;
  double rms_mm = 0;                       // rigid fit residual (0 for the paper's construction)
  std::vector<double> anchor_residual_mm;  // per anchor given, NaN where the anchor was missing
  std::vector<int> sliding;                // positions (in the anchor list) judged to slide
  std::vector<std::string> warnings;       // "anchor 'forehead' slides 3.1 mm relative to ..."
};

// Options for EstimateHeadPose.
struct HeadPoseOptions {
  HeadFrameMethod method = HeadFrameMethod::kRigidFit;
  double slide_warning_mm = 2.0;    // an anchor farther than this from the rigid fit slides
  bool drop_sliding_anchor = true;  // refit without the worst sliding anchor when >= 4 anchors
  void Check() const;               // throws facecap::Error when out of range
};

// anchors_in_camera: the current anchor positions (nullopt = not seen), in layout anchor order.
// neutral_in_head: their neutral positions in the head frame (kRigidFit). paper_order: positions
// of a1..a4 in the anchor list (kPaperAnchors). previous: the last frame's pose, if any. Three
// anchors cannot tell one sliding from the head turning (a forehead riding up with the brows is a
// pitch of the forehead-and-eyes triangle), so when leaving out different anchors gives rigid
// sets, the pose nearest the previous one wins (heads turn smoothly); without it, the most rigid.
// Returns nullopt when too few anchors are seen (kRigidFit: 3, kPaperAnchors: all four) or the
// geometry is degenerate.
std::optional<HeadPose> EstimateHeadPose(const std::vector<std::optional<Eigen::Vector3d>>& anchors_in_camera,
                                         const std::vector<Eigen::Vector3d>& neutral_in_head,
                                         const std::array<int, 4>* paper_order,
                                         const std::vector<std::string>& anchor_names,
                                         const HeadPoseOptions& options = {},
                                         const std::optional<Rigid3d>& previous = std::nullopt);

}  // namespace facecap
