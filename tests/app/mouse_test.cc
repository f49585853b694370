// The studio driven by a real mouse (X events from xdotool under Xvfb), the interactions a user's
// hand makes: clicking the face to give a marker its vertex (Map). Skipped without xdotool or a
// studio build.
#include <gtest/gtest.h>

#include <regex>

#include "app_test_util.h"
#include "test_util.h"

namespace facecap {
namespace {

using testing::HaveXdotool;
using testing::MouseAction;
using testing::NoStudio;
using testing::RunStudioWithMouse;
using testing::ScratchDir;

struct ClickedVertex {
  std::string marker;
  int vertex = -1;
  double x_mm = 0, y_mm = 0, z_mm = 0;
};

std::vector<ClickedVertex> ClickedVertices(const std::string& log) {
  const std::regex line(R"(Map: (\S+) -> vertex (\d+) at \(([-0-9.]+), ([-0-9.]+), ([-0-9.]+)\) mm \(clicked\))");
  std::vector<ClickedVertex> out;
  for (auto it = std::sregex_iterator(log.begin(), log.end(), line); it != std::sregex_iterator(); ++it) {
    const std::smatch& m = *it;
    out.push_back({m[1], std::stoi(m[2]), std::stod(m[3]), std::stod(m[4]), std::stod(m[5])});
  }
  return out;
}

// The 1200x800 studio's viewport spans x 340..1200, y ~45..630; the default face fills its middle.
TEST(Mouse, ClickingTheFaceInMapGivesTheSelectedMarkerThatVertex) {
  if (!HaveXdotool()) GTEST_SKIP() << "xdotool is not installed (scripts/install-deps.sh --test-tools)";
  const std::string dir = ScratchDir("mouse_map");
  const std::string ready = "RBF (biharmonic): 12 centres";  // auto-suggest accepted, forehead selected
  const auto run = RunStudioWithMouse(
      "--screenshot " + dir + "/map.png --size 1200x800 --step Map --markers synth --seconds 25",
      {{ready, 770, 340, {}, "(clicked)", 1}, {"(clicked)", 770, 490, {}, "(clicked)", 2}}, dir + "/map.txt");
  if (NoStudio(run)) GTEST_SKIP();
  ASSERT_EQ(run.exit_code, 0) << run.output;
  const std::vector<ClickedVertex> clicks = ClickedVertices(run.output);
  ASSERT_GE(clicks.size(), 2u) << run.output;  // one per action (more if a dropped event was retried)
  for (const ClickedVertex& c : clicks) {
    EXPECT_EQ(c.marker, "forehead");  // the selection stays: every other marker has its vertex
    EXPECT_LT(std::abs(c.x_mm), 15.0) << "a click in the middle lands near the face's midline";
    EXPECT_GT(c.z_mm, 60.0) << "on the front of the face";
  }
  // 150 px lower on the screen (the chin, clear of the slit between the lips) is lower on the
  // face, by centimetres (the face is ~240 mm tall in ~400 px).
  EXPECT_LT(clicks.back().y_mm, clicks.front().y_mm - 25.0);
  EXPECT_NE(clicks.back().vertex, clicks.front().vertex);
}

}  // namespace
}  // namespace facecap
