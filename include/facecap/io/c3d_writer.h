// C3D files of marker trajectories (C3D.org, "The C3D File Format User Guide", Motion Lab
// Systems 2008): a 512-byte header block, a parameter section (groups POINT, ANALOG, TRIAL,
// MANUFACTURER) and the 3D data, Intel byte order, floating point (POINT:SCALE < 0).
//
// Residual word: for floating-point files the fourth value of each point is a float holding a
// 16-bit integer: high byte = camera mask (bit 0 left, bit 1 right), low byte = residual in
// units of |POINT:SCALE|; -1.0 marks a gap (invalid point, coordinates 0). facecap stores the
// reprojection error in pixels with POINT:SCALE = -0.01 (0.01 px steps, saturating at 2.55 px);
// a residual of 0 marks a carried (filled) marker, as the C3D convention for interpolated points.
#pragma once

#include <string>

#include "facecap/io/marker_trajectories.h"

namespace facecap {

constexpr float kC3dPointScale = -0.01f;

// Writes `t` (positions in mm). Throws facecap::Error for invalid trajectories, more than 255
// labels or 65535 frames, or an I/O failure.
void WriteC3d(const std::string& path, const MarkerTrajectories& t);

}  // namespace facecap
