// Marker layout files, colours, snapping, and the fallback layout for any face mesh.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "facecap/capture/marker_layout.h"
#include "facecap/capture/test_head_mesh.h"
#include "facecap/core/error.h"
#include "facecap/core/mesh_io.h"

namespace facecap {
namespace {

std::string WriteLayout(const std::string& name, const std::string& text) {
  const std::string dir = std::string(FACECAP_TEST_TMP) + "/marker_layout";
  std::filesystem::create_directories(dir);
  const std::string path = dir + "/" + name;
  std::ofstream(path) << text;
  return path;
}

TEST(MarkerLayoutTest, LoadsSnapsAndParsesColours) {
  const std::string path = WriteLayout("ok.json", R"({"markers":[
      {"name":"nose","anchor":true,"colour":"blue","position_mm":[0,-5,112]},
      {"name":"cheek","anchor":"cheek_l","colour":"#FF8000","position_mm":[40,-10,70]},
      {"name":"chin","colour":[10,20,30],"position_mm":[0,-80,50]}]})");
  std::vector<MarkerSpec> markers = LoadMarkerLayout(path);
  ASSERT_EQ(markers.size(), 3u);
  EXPECT_TRUE(markers[0].is_anchor);
  EXPECT_EQ(markers[1].anchor, "cheek_l");
  EXPECT_EQ(markers[1].colour_bgr, Eigen::Vector3d(0, 128, 255));
  EXPECT_EQ(markers[2].colour_bgr, Eigen::Vector3d(30, 20, 10));
  const Mesh head = MakeTestHead();
  const double worst = SnapMarkersToMesh(head, &markers);
  EXPECT_LT(worst, 30.0);
  for (const MarkerSpec& m : markers) {
    ASSERT_GE(m.vertex, 0);
    // Snapped to the nearest vertex: no other vertex is closer.
    const double d = (head.positions_mm[m.vertex].cast<double>() - m.position_mm).norm();
    for (const auto& p : head.positions_mm) EXPECT_GE((p.cast<double>() - m.position_mm).norm(), d - 1e-9);
  }
  EXPECT_THROW(SnapMarkersToMesh(Mesh{}, &markers), Error);
}

TEST(MarkerLayoutTest, MalformedFilesNameTheField) {
  auto expect_error = [](const std::string& text, const std::string& needle) {
    const std::string path = WriteLayout("bad.json", text);
    try {
      LoadMarkerLayout(path);
      ADD_FAILURE() << "accepted: " << text;
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    }
  };
  expect_error(R"({"markers":[{"name":"a","position_mm":[1,2]}]})", "markers[0].position_mm");
  expect_error(R"({"markers":[{"name":"a","position_mm":[1,2,3]},{"name":"a","position_mm":[1,2,3]}]})", "duplicate");
  expect_error(R"({"markers":[{"name":"a","colour":"mauve","position_mm":[1,2,3]}]})", "unknown colour");
  expect_error(R"({"markers":[{"position_mm":[1,2,3]}]})", "markers[0].name");
  expect_error(R"({"markers":[]})", "empty");
  expect_error(R"({"nope":1})", "'markers'");
  expect_error(R"({"markers":)", "not valid JSON");
  EXPECT_THROW(LoadMarkerLayout("/nonexistent/layout.json"), Error);
  EXPECT_THROW(ParseMarkerColour("#12345", "c"), Error);
  EXPECT_THROW(ParseMarkerColour("[1,2,300]", "c"), Error);
}

TEST(MarkerLayoutTest, DefaultLayoutOnTestHeadAndProjectAsset) {
  const Mesh head = MakeTestHead();
  const std::vector<MarkerSpec> markers = DefaultMarkerLayoutFor(head);
  ASSERT_EQ(markers.size(), 12u);
  // All on the front of the face, the nose tip the most forward.
  for (const MarkerSpec& m : markers) EXPECT_GT(head.positions_mm[m.vertex].z(), 30.f) << m.name;
  EXPECT_GT(head.positions_mm[markers[5].vertex].z(), 100.f);
  EXPECT_THROW(DefaultMarkerLayoutFor(Mesh{}), Error);
  // The project's own layout file, when the face engineer's assets are present.
  const std::string asset = std::string(FACECAP_SOURCE_DIR) + "/assets/markers/default_12.json";
  const std::string face = std::string(FACECAP_SOURCE_DIR) + "/assets/faces/default_face.obj";
  if (!std::filesystem::exists(asset) || !std::filesystem::exists(face)) GTEST_SKIP() << "assets not present";
  std::vector<MarkerSpec> def = LoadMarkerLayout(asset);
  EXPECT_EQ(def.size(), 12u);
  const Mesh mesh = LoadMesh(face);
  EXPECT_LT(SnapMarkersToMesh(mesh, &def), 3.0);  // the positions lie on the default face
}

}  // namespace
}  // namespace facecap
