// Printable calibration targets at exact scale: a PNG raster (300 dpi by default, with the
// resolution stored in the file's pHYs chunk so printers keep the scale) or an SVG whose width and
// height are given in millimetres. Print at 100% ("actual size") and measure one pitch to check.
#pragma once

#include <opencv2/core.hpp>
#include <string>

#include "facecap/core/planar_target.h"

namespace facecap::calib {

// The sheet as a grey CV_8UC1 image, dpi pixels per inch, edges anti-aliased (4x4 samples).
// Throws facecap::Error for dpi outside 50..1200.
cv::Mat RenderPrintableTarget(const PlanarTarget& target, double dpi = 300);

// The sheet as SVG (units mm; circles as <circle>, chessboard squares as <rect>).
std::string PrintableTargetSvg(const PlanarTarget& target);

// Writes .png (raster at dpi) or .svg, chosen by the extension. Throws facecap::Error for another
// extension or a write failure.
void WritePrintableTarget(const PlanarTarget& target, const std::string& path, double dpi = 300);

}  // namespace facecap::calib
