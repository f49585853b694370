// Issue 15 in the studio: its start-up numbers are validated like the commands' (a bad number names
// the option, never becomes 0), and the files it writes (the screenshot, the recent-files list) go
// through the atomic writer: a failed write says so and leaves the previous file byte for byte.
#include <gtest/gtest.h>

#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "facecap/core/file_io.h"
#include "test_util.h"

namespace facecap {
namespace {

namespace fs = std::filesystem;

struct Outcome {
  int exit_code = -1;
  std::string output;
};

// Runs `facecap ARGS` under bash (under Xvfb when `display` and there is none), with `env`
// assignments and, when file_limit_kb > 0, every file it writes limited to that size (a full disk).
Outcome Facecap(const std::string& args, const std::string& dir, bool display, const std::string& env = "",
                int file_limit_kb = 0) {
  const std::string log = dir + "/log.txt";
  std::ofstream script(dir + "/run.sh");
  script << "export MESA_SHADER_CACHE_DISABLE=true LIBGL_ALWAYS_SOFTWARE=1 " << env << "\n";
  if (file_limit_kb > 0) script << "ulimit -f " << file_limit_kb << "\n";
  script << "exec '" << FACECAP_EXE << "' " << args << " > '" << log << "' 2>&1\n";
  script.close();
  std::string prefix;
  if (display && std::getenv("DISPLAY") == nullptr) prefix = "xvfb-run -a -s '-screen 0 1280x1024x24' ";
  const int status = std::system((prefix + "bash '" + dir + "/run.sh'").c_str());
  Outcome r;
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.output = ReadFileText(log);
  return r;
}

bool NoStudio(const Outcome& r) { return r.output.find("this build has no studio") != std::string::npos; }

int PartialFiles(const std::string& dir) {
  int n = 0;
  for (const auto& e : fs::recursive_directory_iterator(dir))
    if (e.path().filename().string().find(kPartialFileMarker) != std::string::npos) ++n;
  return n;
}

// Each bad number is refused before a window opens, naming its option and the text given.
TEST(StudioFiles, StartUpNumbersAreValidated) {
  const std::string dir = testing::ScratchDir("studio_files_numbers");
  struct Case {
    const char* args;
    const char* message;
  };
  const Case cases[] = {
      {"--frames 12abc", "--frames expects a whole number, got '12abc'"},
      {"--frames 0", "--frames must be between 1 and 1000000, got 0"},
      {"--frames 4294967297", "--frames must be between 1 and 1000000, got 4294967297"},
      {"--perform-frame -1", "--perform-frame must be >= 0, got -1"},
      {"--perform-frame 99999999999", "--perform-frame must be >= 0, got 99999999999"},
      {"--seconds nan", "--seconds must be between 0 and 600, got nan"},
      {"--min-seconds 5s", "--min-seconds expects a number, got '5s'"},
      {"--size 800x600junk", "--size (height) expects a whole number, got '600junk'"},
      {"--size 99999999999x600", "--size (width) must be between 320 and 16384, got 99999999999"},
      {"--size 800", "--size expects WxH"},
      {"--source synth:12abc", "the seed must be a whole number"},
  };
  for (const Case& c : cases) {
    const Outcome r = Facecap(std::string(c.args) + " --screenshot " + dir + "/s.png", dir, false);
    if (NoStudio(r)) GTEST_SKIP() << "built without the studio";
    EXPECT_EQ(r.exit_code, 1) << c.args << ": " << r.output;
    EXPECT_NE(r.output.find(c.message), std::string::npos) << c.args << ": " << r.output;
    EXPECT_FALSE(fs::exists(dir + "/s.png")) << c.args;
  }
}

// A screenshot that cannot be written (a full disk, simulated with ulimit -f) fails the run with a
// message and keeps the previous picture; a name OpenCV cannot encode is refused by name.
TEST(StudioFiles, AFailedScreenshotKeepsThePreviousFile) {
  const std::string dir = testing::ScratchDir("studio_files_screenshot");
  WriteFileAtomically(dir + "/s.png", "previous\n");
  const std::string args = "--screenshot " + dir + "/s.png --size 800x600 --frames 2";
  const Outcome full = Facecap(args, dir, true, "XDG_CONFIG_HOME='" + dir + "/config'", 16);
  if (NoStudio(full)) GTEST_SKIP() << "built without the studio";
  EXPECT_EQ(full.exit_code, 1) << full.output;
  EXPECT_NE(full.output.find("cannot write the screenshot"), std::string::npos) << full.output;
  EXPECT_NE(full.output.find("s.png is unchanged"), std::string::npos) << full.output;
  EXPECT_EQ(ReadFileText(dir + "/s.png"), "previous\n");
  EXPECT_EQ(PartialFiles(dir), 0);
  const Outcome bad = Facecap("--screenshot " + dir + "/s.nope --size 800x600 --frames 2", dir, true);
  EXPECT_EQ(bad.exit_code, 1) << bad.output;
  EXPECT_NE(bad.output.find("s.nope: cannot encode the screenshot"), std::string::npos) << bad.output;
  EXPECT_FALSE(fs::exists(dir + "/s.nope"));
  // With room, the same run replaces the previous file with the picture.
  const Outcome ok = Facecap(args, dir, true, "XDG_CONFIG_HOME='" + dir + "/config'");
  EXPECT_EQ(ok.exit_code, 0) << ok.output;
  EXPECT_FALSE(cv::imread(dir + "/s.png").empty());
  EXPECT_EQ(PartialFiles(dir), 0);
}

// Opening a mesh saves the recent-files list atomically; a list that cannot be saved is a warning
// in the log and the studio carries on (the previous list is untouched).
TEST(StudioFiles, RecentFilesAreSavedAtomically) {
  const std::string dir = testing::ScratchDir("studio_files_recent");
  const std::string face = std::string(FACECAP_SOURCE_DIR) + "/assets/faces/default_face.obj";
  const std::string args = "--mesh " + face + " --screenshot " + dir + "/s.png --size 800x600 --frames 2";
  const Outcome r = Facecap(args, dir, true, "XDG_CONFIG_HOME='" + dir + "/config'");
  if (NoStudio(r)) GTEST_SKIP() << "built without the studio";
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const nlohmann::json recent = nlohmann::json::parse(ReadFileText(dir + "/config/facecap/recent.json"));
  ASSERT_EQ(recent.at("recent").size(), 1u) << recent.dump();
  EXPECT_EQ(recent["recent"][0], face);
  EXPECT_EQ(PartialFiles(dir), 0);
  // The list's place is taken by a folder: the rename cannot replace it.
  fs::create_directories(dir + "/blocked/facecap/recent.json/keep");
  const Outcome blocked = Facecap(args, dir, true, "XDG_CONFIG_HOME='" + dir + "/blocked'");
  EXPECT_EQ(blocked.exit_code, 0) << blocked.output;
  EXPECT_NE(blocked.output.find("recent files not saved"), std::string::npos) << blocked.output;
  EXPECT_TRUE(fs::is_directory(dir + "/blocked/facecap/recent.json/keep"));
  EXPECT_EQ(PartialFiles(dir), 0);
}

}  // namespace
}  // namespace facecap
