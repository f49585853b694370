// `facecap perform --layout FILE` (issue 11): auto-suggested correspondences from the layout the
// tracker used, here a user's own names for the stickers, not only default-12.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "facecap/io/marker_csv.h"
#include "facecap/tracking/marker_layout.h"

namespace facecap {
namespace {

int RunFacecap(const std::string& args, std::string* output) {
  const std::string log = std::string(FACECAP_TEST_TMP) + "/perform_layout.log";
  const int rc = std::system((std::string(FACECAP_EXE) + " " + args + " > " + log + " 2>&1").c_str());
  std::ifstream in(log);
  std::stringstream text;
  text << in.rdbuf();
  *output = text.str();
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

TEST(PerformLayout, AutoSuggestUsesTheTrackersLayout) {
  const std::string dir = std::string(FACECAP_TEST_TMP) + "/perform_layout";
  std::filesystem::create_directories(dir);
  // The user's layout: default-12's places under other names.
  MarkerLayout layout = LoadDefaultTrackingLayout();
  layout.name = "my-stickers";
  for (LayoutMarker& m : layout.markers) m.name = "s_" + m.name;
  const std::string layout_path = dir + "/my_layout.json";
  std::ofstream(layout_path) << MarkerLayoutToJson(layout).dump(1);
  // A still take: every marker at its layout place in the head frame.
  const std::string csv = dir + "/markers.csv";
  {
    MarkerCsvWriter writer(csv, layout.Names());
    for (int f = 0; f < 6; ++f) {
      TrackedFrame tf;
      tf.index = f;
      tf.time_s = f / 30.0;
      tf.template_initialised = tf.neutral_ready = true;
      for (const LayoutMarker& m : layout.markers) {
        TrackedMarker tm;
        tm.status = MarkerStatus::kTracked;
        tm.point_in_head_mm = m.position_mm;
        tm.divergence_mm = Eigen::Vector3d::Zero();
        tm.point_in_left_mm = tm.raw_point_in_left_mm = m.position_mm + Eigen::Vector3d(0, 0, 600);
        tf.markers.push_back(tm);
      }
      writer.Write(tf);
    }
    writer.Close();
  }
  std::string out;
  // Without the layout, default-12's names are not in the file: a clear message, no output.
  const std::string glb_default = dir + "/default.glb";
  EXPECT_NE(RunFacecap("perform --markers " + csv + " --out " + glb_default, &out), 0) << out;
  EXPECT_NE(out.find("anchors"), std::string::npos) << out;
  EXPECT_FALSE(std::filesystem::exists(glb_default));
  // With it: correspondences for every marker, a glb, and the layout kept in the saved setup.
  const std::string glb = dir + "/mine.glb", setup = dir + "/setup.json";
  ASSERT_EQ(
      RunFacecap("perform --markers " + csv + " --layout " + layout_path + " --out " + glb + " --save-setup " + setup,
                 &out),
      0)
      << out;
  EXPECT_TRUE(std::filesystem::exists(glb));
  std::ifstream in(setup);
  const nlohmann::json j = nlohmann::json::parse(in);
  ASSERT_TRUE(j.contains("marker_layout")) << j.dump().substr(0, 300);
  EXPECT_EQ(j["marker_layout"]["name"], "my-stickers");
  // A layout file that is not one: the error names it.
  std::ofstream(dir + "/bad.json") << "{\"markers\": 3}";
  EXPECT_NE(RunFacecap("perform --markers " + csv + " --layout " + dir + "/bad.json --out " + dir + "/bad.glb", &out),
            0);
  EXPECT_NE(out.find("bad.json"), std::string::npos) << out;
}

}  // namespace
}  // namespace facecap
