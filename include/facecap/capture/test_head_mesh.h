// A procedural stand-in head for tests and for the synthetic subject when no face mesh is given:
// the front of an ellipsoid (open at the back, like a face mask) with a nose, mm, +Y up, +Z out
// of the face, origin at the ellipsoid centre.
#pragma once

#include "facecap/core/mesh.h"

namespace facecap {

struct TestHeadOptions {
  double half_width_mm = 75;    // x semi-axis
  double half_height_mm = 100;  // y semi-axis
  double half_depth_mm = 90;    // z semi-axis
  double nose_height_mm = 22;   // Gaussian bump along +Z at (0, nose_y_mm)
  double nose_sigma_mm = 11;
  double nose_y_mm = -5;
  int columns = 64;  // samples in longitude (-100 deg .. +100 deg)
  int rows = 56;     // samples in latitude (-70 deg .. +75 deg)
  // Throws facecap::Error for non-positive sizes or fewer than 4 rows/columns.
  void Check() const;
};

// Counter-clockwise triangles seen from outside (outward normals).
Mesh MakeTestHead(const TestHeadOptions& options = {});

}  // namespace facecap
