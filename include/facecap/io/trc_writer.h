// TRC marker files (OpenSim / Motion Analysis "Track Row Column", PathFileType 4, (X/Y/Z)):
// tab-separated, a three-line preamble (DataRate, CameraRate, NumFrames, NumMarkers, Units,
// OrigDataRate, OrigDataStartFrame, OrigNumFrames), then marker names over X/Y/Z sub-columns,
// a blank line, and one row per frame "Frame# Time X1 Y1 Z1 ...". Gaps are empty fields, which
// OpenSim reads as missing (NaN) markers.
#pragma once

#include <string>

#include "facecap/io/marker_trajectories.h"

namespace facecap {

// Throws facecap::Error for invalid trajectories, labels with tabs, or an I/O failure.
void WriteTrc(const std::string& path, const MarkerTrajectories& t);

}  // namespace facecap
