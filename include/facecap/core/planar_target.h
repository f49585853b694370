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
  std::string spec;                        // e.g. "chessboard:9x6:25" or "circles30"
  std::vector<Eigen::Vector3d> points_mm;  // features in detection order, z = 0 (target frame)
  int cols = 0, rows = 0;                  // inner corners / grid size, where the kind has a grid
  double pitch_mm = 0;                     // square size or circle spacing
  double circle_radius_mm = 0;             // circle targets
  std::vector<double> radii_mm;            // per-point circle radius (circle kinds; circles30 has
                                           // larger orientation marks), same order as points_mm
  double width_mm = 0, height_mm = 0;      // printed extent, margins included; the sheet spans
  Eigen::Vector2d sheet_origin_mm{0, 0};   // [origin, origin + (width, height)] in target x, y

  // Printed reflectance at a point of the plane (target frame, mm): 0 = black ink, 1 = white paper;
  // outside the sheet returns -1. Used to print the target and to render it synthetically.
  float IntensityAt(double x_mm, double y_mm) const;
};

// "chessboard:NXxNY:SQUARE_MM" (inner corners), "acircles:NXxNY:PITCH_MM", or "circles30".
// Throws facecap::Error naming the malformed part of the spec.
PlanarTarget ParseTargetSpec(const std::string& spec);

// Chessboard with cols x rows inner corners (>= 2 each) of square_mm squares; corner (c, r) is at
// (c, r) * square_mm, row-major; the square beyond corner 0 is black; a white margin of one square.
PlanarTarget MakeChessboard(int cols, int rows, double square_mm);
// OpenCV's asymmetric circle grid (cv::CALIB_CB_ASYMMETRIC_GRID, pattern size cols x rows):
// circle (j, i) at ((2j + i % 2) * pitch, i * pitch), radius 0.3 * pitch.
PlanarTarget MakeAsymmetricCircles(int cols, int rows, double pitch_mm);
// The paper's 30-circle target from its layout file (assets/targets/circles30.json by default).
// Throws facecap::Error naming the file and the field for a missing or malformed layout.
PlanarTarget LoadCircles30(const std::string& layout_json_path = "");

}  // namespace facecap
