#include "facecap/calib/rig_yaml_subset.h"

#include <gtest/gtest.h>

#include <fstream>
#include <sstream>
#include <string>

#include "facecap/calib/rig_file.h"
#include "facecap/core/error.h"

namespace facecap::calib {
namespace {

std::string Refusal(const std::string& text) {
  try {
    CheckRigYamlSubset(text, "rig.yml");
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST(RigYamlSubset, AcceptsWhatSaveRigWrites) {
  RigFile r;
  CameraIntrinsics k;
  k.width_px = 640, k.height_px = 480, k.fx_px = k.fy_px = 800, k.cx_px = 320, k.cy_px = 240;
  k.dist = {-0.08, 0.02, 5e-4, -3e-4, 0};
  r.rig.left = r.rig.right = k;
  r.rig.right_from_left.t_mm = {-120, 0, 0};
  r.method = "zhang";
  r.target = "chessboard 9x6 (25 mm)";
  const std::string path = std::string(FACECAP_TEST_TMP) + "/rig_yaml_subset.yml";
  SaveRig(path, r);
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  EXPECT_EQ(Refusal(text.str()), "");
  EXPECT_EQ(LoadRig(path).target, r.target);
}

TEST(RigYamlSubset, AcceptsHandEditedFiles) {
  EXPECT_EQ(Refusal(""), "");
  EXPECT_EQ(Refusal("%YAML:1.0\n---\n# a comment\n\nimage_width: 640\n"), "");
  EXPECT_EQ(Refusal("K1: !!opencv-matrix\n  rows: 3\n  data: [ 1., 2.,\n    3e+02 ]\nbaseline_mm: 120.\n"), "");
  EXPECT_EQ(Refusal("errors:\n   a: -1.\n   b: 0\nmethod: tsai-coplanar\n"), "");
  EXPECT_EQ(Refusal("<?xml version=\"1.0\"?>\n<opencv_storage>\n"), "");  // XML: OpenCV's own parser
}

TEST(RigYamlSubset, RefusesWhatHangsOpenCVWithTheLine) {
  EXPECT_NE(Refusal("%YAML:1.0\n s: 3\n1 (-\n").find("rig.yml: line 3: expected 'key: value'"), std::string::npos);
  EXPECT_NE(Refusal("%YAML:1.0\n  1 (\n").find("line 2"), std::string::npos);
}

TEST(RigYamlSubset, RefusesMalformedStructure) {
  EXPECT_NE(Refusal("a: 1\n  b: 2\n").find("line 2: indentation"), std::string::npos);
  EXPECT_NE(Refusal("a:\n    b: 2\n  c: 3\n").find("line 3: indentation"), std::string::npos);
  EXPECT_NE(Refusal("data: [ 1, 2\nx: 3\n").find("line 2: 'x' inside a sequence"), std::string::npos);
  EXPECT_NE(Refusal("data: [ 1, 2,\n").find("no closing ']'"), std::string::npos);
  EXPECT_NE(Refusal("data: [ 1 ] x\n").find("text after the closing ']'"), std::string::npos);
  EXPECT_NE(Refusal("date: \"2026\n").find("quoted string"), std::string::npos);
  EXPECT_NE(Refusal("a b: 1\n").find("the key \"a b\""), std::string::npos);
  EXPECT_NE(Refusal("a: {1\n").find("'{' in the value of 'a'"), std::string::npos);
  EXPECT_NE(Refusal("a: &x 1\n").find("'&' starting the value of 'a'"), std::string::npos);
  EXPECT_NE(Refusal("a:\t1\n").find("tab"), std::string::npos);
  EXPECT_NE(Refusal(std::string("a: 1\0", 5)).find("NUL"), std::string::npos);
}

}  // namespace
}  // namespace facecap::calib
