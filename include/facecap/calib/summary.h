// The result of an iterative solve (STYLE.md, "Bad input", case 3).
#pragma once

#include <string>

namespace facecap::calib {

struct Summary {
  bool converged = false;
  int iterations = 0;
  double initial_cost = 0;  // 0.5 * sum of squared residuals before the solve
  double final_cost = 0;    // ... and after it
  double rms_px = 0;        // reprojection RMS in pixels, where the solve is a camera fit
  std::string message;      // why it stopped, or what went wrong
};

}  // namespace facecap::calib
