// `facecap --help` lists every studio option the studio accepts (ParseStudioOptions) and every
// command; an unknown option points at --help.
#include <gtest/gtest.h>

#include <string>

#include "app_test_util.h"

namespace {

TEST(Help, ListsEveryStudioOptionAndCommand) {
  const std::string log = std::string(FACECAP_TEST_TMP) + "/help.log";
  const auto r = facecap::testing::RunFacecap("--help", log);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  // Every option ParseStudioOptions accepts (src/app/studio/studio.cc).
  for (const char* option : {"--mesh", "--step", "--source", "--markers", "--setup", "--expression", "--calibrate-demo",
                             "--perform-frame", "--perform-run", "--stream", "--stream-format", "--export",
                             "--track-mask", "--screenshot", "--frames", "--seconds", "--size"})
    EXPECT_NE(r.output.find(std::string(option) + " "), std::string::npos) << option << " is not in --help";
  EXPECT_NE(r.output.find("osc://HOST:PORT"), std::string::npos);
  for (const char* command : {"calibrate", "track", "perform", "demo", "record", "evaluate"})
    EXPECT_NE(r.output.find(std::string("  ") + command + " "), std::string::npos) << command;
  size_t start = 0;  // no line wider than 120 columns
  while (start < r.output.size()) {
    const size_t end = r.output.find('\n', start);
    const size_t len = (end == std::string::npos ? r.output.size() : end) - start;
    EXPECT_LE(len, 120u) << r.output.substr(start, len);
    if (end == std::string::npos) break;
    start = end + 1;
  }
}

TEST(Help, AnUnknownCommandPointsAtHelp) {
  const std::string log = std::string(FACECAP_TEST_TMP) + "/help_unknown.log";
  const auto r = facecap::testing::RunFacecap("no-such-command", log);
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.output.find("facecap --help"), std::string::npos) << r.output;
}

}  // namespace
