// Runs the facecap executable from tests: commands, and the studio under Xvfb when there is no display.
#pragma once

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

}  // namespace facecap::testing
