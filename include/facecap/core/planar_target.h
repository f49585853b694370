// Planar calibration targets: their geometry in the target frame (plane z = 0, mm) and their
// printed appearance. Calibration detects them (src/calib); the synthetic subject renders them
// (src/capture) from the same description, so both always agree.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

namespace facecap {

enum class TargetKind { kChessboard, kAsymmetricCircles, kCircles30 };

struct PlanarTarget {
  TargetKind kind = TargetKind::kChessboard;
  std::string spec;                       // e.g. "chessboard:9x6:25" or "circles30"
  std::vector<Eigen::Vector3d> points_mm; // features in detection order, z = 0 (target frame)
  int cols = 0, rows = 0;                 // inner corners / grid size, where the kind has a grid
  double pitch_mm = 0;                    // square size or circle spacing
  double circle_radius_mm = 0;            // circle targets
  double width_mm = 0, height_mm = 0;     // printed extent, margins included; the sheet spans
  Eigen::Vector2d sheet_origin_mm{0, 0};  // [origin, origin + (width, height)] in target x, y

  // Printed reflectance at a point of the plane (target frame, mm): 0 = black ink, 1 = white paper;
  // outside the sheet returns -1. Used to print the target and to render it synthetically.
  float IntensityAt(double x_mm, double y_mm) const;
};

// "chessboard:NXxNY:SQUARE_MM" (inner corners), "acircles:NXxNY:PITCH_MM", or "circles30".
// Throws facecap::Error naming the malformed part of the spec.
PlanarTarget ParseTargetSpec(const std::string& spec);

}  // namespace facecap
