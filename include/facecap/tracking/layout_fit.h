// Labels unlabelled 3D candidates by fitting the marker layout to them (template initialisation,
// Algorithm 1 lines 12-13): a similarity transform camera_from_layout (rotation, translation,
// uniform scale; Umeyama 1991) and a one-to-one assignment are alternated (ICP with the Hungarian
// method instead of nearest neighbours), from starting rotations around "subject faces the
// camera" (layout +Y up -> camera -y, layout +Z out of the face -> camera -z). Proper rotations
// only, so the subject's left is never mirrored onto the right.
#pragma once

#include <Eigen/Core>
#include <optional>
#include <vector>

#include "facecap/tracking/marker_layout.h"

namespace facecap {

struct LayoutFitOptions {
  double max_rms_mm = 12.0;                 // reject fits worse than this (the layout is only a rough face)
  double min_scale = 0.6, max_scale = 1.6;  // the subject's face vs. the canonical one
  int iterations = 8;                       // assignment / fit rounds per start
  void Check() const;                       // throws facecap::Error when out of range
};

struct LayoutFit {
  std::vector<int> point_of_marker;                 // per layout marker, index into the points (-1: none, partial fits)
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();  // camera_from_layout rotation
  Eigen::Vector3d t_mm{0, 0, 0};
  double scale = 1;
  double rms_mm = 0;  // after the fit, in the camera frame
};

// points_in_camera must hold exactly layout.size() points; nullopt when no start gives a fit
// within the options' limits. Throws facecap::Error on a count mismatch.
std::optional<LayoutFit> FitLayoutToPoints(const MarkerLayout& layout,
                                           const std::vector<Eigen::Vector3d>& points_in_camera,
                                           const LayoutFitOptions& options = {});

// The same for some of the markers seen (a hand, a turned head): 4 <= points <= layout.size(); each
// point takes one marker, markers left over get -1. Throws facecap::Error on other counts.
std::optional<LayoutFit> FitLayoutToSomePoints(const MarkerLayout& layout,
                                               const std::vector<Eigen::Vector3d>& points_in_camera,
                                               const LayoutFitOptions& options = {});

}  // namespace facecap
