// Runs the facecap executable from tests: commands, and the studio under Xvfb when there is no display.
#pragma once

#include <opencv2/core.hpp>

#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <sys/wait.h>

namespace facecap::testing {

struct RunResult {
  int exit_code = -1;
  std::string output;  // stdout and stderr together
};

// Runs `facecap ARGS` through the shell; output is captured in a file beside `log_path`.
inline RunResult RunFacecap(const std::string& args, const std::string& log_path, bool needs_display = false) {
  std::string prefix;
  if (needs_display && std::getenv("DISPLAY") == nullptr)
    prefix = "xvfb-run -a -s '-screen 0 1920x1080x24' ";
  const std::string command = prefix + "'" + FACECAP_EXE + "' " + args + " > '" + log_path + "' 2>&1";
  const int status = std::system(command.c_str());
  RunResult r;
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  std::ifstream in(log_path);
  std::stringstream ss;
  ss << in.rdbuf();
  r.output = ss.str();
  return r;
}

// True when the binary was built without the studio (FACECAP_BUILD_STUDIO=OFF): GUI tests skip.
inline bool NoStudio(const RunResult& run) {
  return run.exit_code == 2 && run.output.find("no studio") != std::string::npos;
}

// The studio's fixed layout (src/app/studio/studio.cc): a 340 px workflow column on the left, a
// 170 px message strip at the bottom, the central views in between.
constexpr int kLeftColumnPx = 340, kBottomStripPx = 170;

// The default face's shaded skin in a screenshot.
inline bool IsSkin(const cv::Vec3b& bgr) {
  const int b = bgr[0], g = bgr[1], r = bgr[2];
  return r > 110 && r > g + 12 && g > b + 4;
}

// Pixels of the 3D viewport (right of the column, above the strip) within `tolerance` of a colour.
inline int CountViewportPixelsNear(const cv::Mat& shot, const cv::Vec3b& bgr, int tolerance) {
  int n = 0;
  for (int y = 60; y < shot.rows - kBottomStripPx; ++y)
    for (int x = kLeftColumnPx + 10; x < shot.cols; ++x) {
      const cv::Vec3b p = shot.at<cv::Vec3b>(y, x);
      if (std::abs(p[0] - bgr[0]) <= tolerance && std::abs(p[1] - bgr[1]) <= tolerance &&
          std::abs(p[2] - bgr[2]) <= tolerance)
        ++n;
    }
  return n;
}

}  // namespace facecap::testing
