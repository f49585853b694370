// `facecap demo` end to end on a short take: every stage runs, the report has the fields the issue
// asks for, and each stage's error against the truth is within what the stages deliver.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "facecap/io/gltf_export.h"

namespace facecap {
namespace {

namespace fs = std::filesystem;

int RunFacecap(const std::string& args, std::string* output) {
  const std::string log = std::string(FACECAP_TEST_TMP) + "/demo_command.log";
  const int rc = std::system((std::string(FACECAP_EXE) + " " + args + " > " + log + " 2>" + log + ".err").c_str());
  std::ifstream in(log), err(log + ".err");
  std::stringstream out_text, err_text;
  out_text << in.rdbuf();
  err_text << err.rdbuf();
  *output = out_text.str() + err_text.str();
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

TEST(DemoCommand, WholeSystemOnTheVirtualSubject) {
  const std::string dir = std::string(FACECAP_TEST_TMP) + "/demo";
  fs::remove_all(dir);
  std::string out;
  ASSERT_EQ(RunFacecap("demo --out " + dir + " --frames 36 --neutral-frames 6 --calib-views 5 --json", &out), 0) << out;
  const auto r = nlohmann::json::parse(out.substr(0, out.rfind('}') + 1));
  for (const char* key : {"marker_error_mm", "ik_residual_mm", "vertex_rms_mm", "head_rotation_error_deg",
                          "contraction_rmse", "stage_ms", "calibration"})
    ASSERT_TRUE(r.contains(key)) << key;
  for (const char* stage : {"render_calibration", "calibrate", "render_take", "track", "map", "ik", "deform", "export"})
    EXPECT_TRUE(r["stage_ms"].contains(stage)) << stage;
  EXPECT_EQ(r["frames"], 42);
  EXPECT_LT(r["calibration"]["baseline_error_mm"].get<double>(), 0.5);
  // Raw triangulated markers (issue 6's figure; measured 0.32 mm RMS on this short take), every
  // marker visible in both views tracked through the jaw opening of "surprise".
  EXPECT_LT(r["marker_error_mm"].get<double>(), 0.4);
  EXPECT_EQ(r["markers_visible_tracked"], r["markers_visible_both"]);
  EXPECT_GT(r["markers_visible_both"].get<int>(), 0);
  EXPECT_LT(r["head_rotation_error_deg"].get<double>(), 1.5);
  EXPECT_EQ(r["correspondences_correct"], 12);
  EXPECT_LT(r["ik_residual_mm"].get<double>(), 0.5);
  EXPECT_LT(r["vertex_rms_mm"].get<double>(), 1.0);      // issue 7's goal (measured 0.38 mm)
  EXPECT_LT(r["vertex_rms_max_mm"].get<double>(), 2.0);  // worst frame (measured 0.95 mm)
  EXPECT_LT(r["contraction_rmse"].get<double>(), 0.3);
  EXPECT_GE(r["expression_accuracy"].get<double>(), 0.7);
  // The outputs are there and readable.
  const io::GlbAnimation glb = io::ReadAnimatedGlb(dir + "/anim.glb");
  EXPECT_EQ(glb.key_times_s.size(), 42u);  // every frame a key of the compact basis' weights
  EXPECT_GT(glb.target_offsets_mm.size(), 0u);
  for (const char* f : {"curves.csv", "markers.csv", "setup.json", "report.json"})
    EXPECT_TRUE(fs::exists(dir + "/" + f)) << f;
}

TEST(DemoCommand, BadArgumentsFail) {
  std::string out;
  EXPECT_NE(RunFacecap("demo --frames 0", &out), 0);
  EXPECT_NE(out.find("--frames"), std::string::npos) << out;
  EXPECT_NE(RunFacecap("demo --solver gauss", &out), 0);
  EXPECT_NE(out.find("--solver"), std::string::npos) << out;
}

}  // namespace
}  // namespace facecap
