// Runs the facecap executable from tests: commands, and the studio under Xvfb when there is no display.
#pragma once

#include <opencv2/core.hpp>

#include <sys/wait.h>
#include <cstdlib>
#include <fstream>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

namespace facecap::testing {

struct RunResult {
  int exit_code = -1;
  std::string output;  // stdout and stderr together
};

enum class Display { kNone, kAny, kOwn };

// Runs a shell command and reads the log it wrote to `log_path`. kAny: under Xvfb when there is no
// display; kOwn: always on an X server of its own (mouse events must reach this window, not
// another test's window on a shared display).
inline RunResult RunShell(const std::string& command, const std::string& log_path, Display display) {
  std::string prefix;
  if (display == Display::kOwn || (display == Display::kAny && std::getenv("DISPLAY") == nullptr))
    prefix = "xvfb-run -a -s '-screen 0 1920x1080x24' ";
  const int status = std::system((prefix + command).c_str());
  RunResult r;
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  std::ifstream in(log_path);
  std::stringstream ss;
  ss << in.rdbuf();
  r.output = ss.str();
  return r;
}

// Runs `facecap ARGS` through the shell; output is captured in a file beside `log_path`.
inline RunResult RunFacecap(const std::string& args, const std::string& log_path, bool needs_display = false) {
  return RunShell("'" + std::string(FACECAP_EXE) + "' " + args + " > '" + log_path + "' 2>&1", log_path,
                  needs_display ? Display::kAny : Display::kNone);
}

// A real mouse action on the studio window (X events through xdotool, as a user's hand makes
// them): once the studio's log shows `after_log` (empty: after 5 s), press button 1 at window pixel
// (x, y); with drag_to, move there with the button held (a brush stroke), then release.
struct MouseAction {
  std::string after_log;
  int x = 0, y = 0;
  std::optional<cv::Point> drag_to;
  // When set, the action is repeated (at most 3 times, 4 s apart) until the log holds
  // `expect_log` at least `expect_count` times: a loaded X server may drop a synthetic event.
  std::string expect_log;
  int expect_count = 1;
};

// True when xdotool (Debian's package, installed by scripts/install-deps.sh --test-tools) is here.
inline bool HaveXdotool() { return std::system("command -v xdotool > /dev/null 2>&1") == 0; }

// Runs the studio (`facecap ARGS`, which must keep it open long enough: --seconds) on an Xvfb
// server of its own and performs `actions` on its window in order, each waiting at most 60 s for
// its log line.
inline RunResult RunStudioWithMouse(const std::string& args, const std::vector<MouseAction>& actions,
                                    const std::string& log_path) {
  const std::string script_path = log_path + ".sh";
  std::ofstream script(script_path);
  script << "'" << FACECAP_EXE << "' " << args << " > '" << log_path << "' 2>&1 &\n"
         << "pid=$!\n";
  for (const MouseAction& a : actions) {
    if (a.after_log.empty())
      script << "sleep 5\n";
    else
      script << "for i in $(seq 300); do grep -qF '" << a.after_log << "' '" << log_path
             << "' && break; kill -0 $pid 2>/dev/null || break; sleep 0.2; done; sleep 1\n";
    // Xvfb has no window manager: the studio's window sits at the screen's origin, so window pixels
    // are screen pixels (no window lookup, which races with GLFW's window creation).
    script << "for try in 1 2 3; do\n"
           << "xdotool mousemove " << a.x << " " << a.y << "; sleep 0.5\n"
           << "xdotool mousedown 1; sleep 0.3\n";
    if (a.drag_to) {
      for (int k = 1; k <= 8; ++k) {
        const int x = a.x + (a.drag_to->x - a.x) * k / 8, y = a.y + (a.drag_to->y - a.y) * k / 8;
        script << "xdotool mousemove " << x << " " << y << "; sleep 0.1\n";
      }
    }
    script << "xdotool mouseup 1; sleep 0.5\n";
    if (a.expect_log.empty()) {
      script << "break\n";
    } else {
      script << "for i in $(seq 20); do [ $(grep -cF '" << a.expect_log << "' '" << log_path << "') -ge "
             << a.expect_count << " ] && break 2; sleep 0.2; done\n";
    }
    script << "done\n";
  }
  script << "wait $pid\n";
  script.close();
  return RunShell("bash '" + script_path + "'", log_path, Display::kOwn);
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
