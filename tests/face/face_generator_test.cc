#include "facecap/face/face_generator.h"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <Eigen/Geometry>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>

#include "facecap/core/error.h"
#include "facecap/core/mesh_io.h"

namespace facecap::face {
namespace {

const GeneratedFace& DefaultFace() {
  static const GeneratedFace face = GenerateDefaultFace();
  return face;
}

TEST(FaceGenerator, VertexCountInRange) {
  const Mesh& mesh = DefaultFace().mesh;
  EXPECT_GE(mesh.VertexCount(), 5000);
  EXPECT_LE(mesh.VertexCount(), 20000);
  EXPECT_EQ(DefaultFace().regions.size(), mesh.positions_mm.size());
}

TEST(FaceGenerator, ManifoldAndConsistentlyOriented) {
  const TopologyReport topo = AnalyseTopology(DefaultFace().mesh);
  EXPECT_TRUE(topo.IsManifold()) << topo.non_manifold_edges << " non-manifold edges";
  EXPECT_TRUE(topo.IsConsistentlyOriented()) << topo.inconsistent_edges << " inconsistent edges";
  EXPECT_GT(topo.boundary_edges, 0);  // the mask's rim
}

TEST(FaceGenerator, NoDegenerateTrianglesAndFinite) {
  const Mesh& mesh = DefaultFace().mesh;
  for (const auto& p : mesh.positions_mm) ASSERT_TRUE(p.allFinite());
  int degenerate = 0;
  for (const auto& t : mesh.triangles) {
    const Eigen::Vector3f n =
        (mesh.positions_mm[t[1]] - mesh.positions_mm[t[0]]).cross(mesh.positions_mm[t[2]] - mesh.positions_mm[t[0]]);
    if (n.norm() < 1e-4f) ++degenerate;
  }
  EXPECT_EQ(degenerate, 0);
}

// Every vertex has at most one open fan of triangles (no "bow-tie" vertices).
TEST(FaceGenerator, NoBowTieVertices) {
  const Mesh& mesh = DefaultFace().mesh;
  std::vector<int> boundary_degree(mesh.VertexCount(), 0);
  std::map<std::pair<int, int>, int> uses;
  for (const auto& t : mesh.triangles)
    for (int k = 0; k < 3; ++k) ++uses[{std::min(t[k], t[(k + 1) % 3]), std::max(t[k], t[(k + 1) % 3])}];
  for (const auto& [e, n] : uses)
    if (n == 1) ++boundary_degree[e.first], ++boundary_degree[e.second];
  for (int v = 0; v < mesh.VertexCount(); ++v) ASSERT_LE(boundary_degree[v], 2) << "vertex " << v;
}

TEST(FaceGenerator, OutwardNormals) {
  const GeneratedFace& face = DefaultFace();
  const auto normals = ComputeVertexNormals(face.mesh);
  auto normal_at = [&](const std::string& name) { return normals[face.landmarks.Get(name).vertex]; };
  EXPECT_GT(normal_at("nose_tip").z(), 0.8f);
  EXPECT_GT(normal_at("forehead").z(), 0.8f);
  EXPECT_GT(normal_at("chin").z(), 0.6f);
  EXPECT_GT(normal_at("cheek_l").x(), 0.1f);  // the left cheek faces left (+X)
  EXPECT_LT(normal_at("cheek_r").x(), -0.1f);
  EXPECT_LT(normal_at("chin_bottom").y(), 0.0f);  // under the chin faces down
  // The eyeballs' normals point away from their centres.
  for (const char* side : {"l", "r"}) {
    const Eigen::Vector3f c = face.landmarks.Position(std::string("eyeball_centre_") + side);
    const int pupil = face.landmarks.Get(std::string("pupil_") + side).vertex;
    EXPECT_GT(normals[pupil].dot((face.mesh.positions_mm[pupil] - c).normalized()), 0.95f);
  }
}

TEST(FaceGenerator, AdultSizeInMillimetres) {
  const GeneratedFace& face = DefaultFace();
  const Bounds b = ComputeBounds(face.mesh.positions_mm);
  EXPECT_NEAR(b.Size().x(), 145.0f, 15.0f);
  EXPECT_NEAR(b.Size().y(), 237.0f, 10.0f);
  EXPECT_GT(b.max.z(), 100.0f);  // the nose tip, ahead of the head's centre
  const auto& lm = face.landmarks;
  // Hairline (top of the mask) to chin ~ 190 mm; eye corners ~ 92 mm apart outside; mouth ~ 50 mm.
  EXPECT_NEAR(b.max.y() - lm.Position("chin_bottom").y(), 200.0f, 15.0f);
  EXPECT_NEAR((lm.Position("eye_outer_l") - lm.Position("eye_outer_r")).norm(), 92.0f, 6.0f);
  EXPECT_NEAR((lm.Position("mouth_l") - lm.Position("mouth_r")).norm(), 50.0f, 4.0f);
  EXPECT_NEAR(lm.Position("nose_tip").x(), 0.0f, 1e-3f);
  EXPECT_GT(lm.Position("nose_tip").z(), lm.Position("upper_lip").z());
  EXPECT_GT(lm.Position("brow_l").y(), lm.Position("eye_outer_l").y());
  EXPECT_GT(lm.Position("nose_base").y(), lm.Position("upper_lip").y());
  EXPECT_GT(lm.Position("eye_outer_l").x(), 0.0f);  // _l is +X
}

TEST(FaceGenerator, MirrorSymmetric) {
  const GeneratedFace& face = DefaultFace();
  for (const char* name : {"eye_outer", "mouth", "cheek", "brow", "jaw_angle"}) {
    const Eigen::Vector3f l = face.landmarks.Position(std::string(name) + "_l");
    const Eigen::Vector3f r = face.landmarks.Position(std::string(name) + "_r");
    EXPECT_NEAR(l.x(), -r.x(), 1e-3f) << name;
    EXPECT_NEAR(l.y(), r.y(), 1e-3f) << name;
    EXPECT_NEAR(l.z(), r.z(), 1e-3f) << name;
  }
}

TEST(FaceGenerator, MouthSlitIsOpen) {
  const GeneratedFace& face = DefaultFace();
  ASSERT_GT(face.upper_lip_slit_vertices.size(), 10u);
  ASSERT_EQ(face.upper_lip_slit_vertices.size(), face.lower_lip_slit_vertices.size());
  // No triangle joins an upper-lip slit vertex to a lower-lip slit vertex.
  std::set<int> upper(face.upper_lip_slit_vertices.begin(), face.upper_lip_slit_vertices.end());
  std::set<int> lower(face.lower_lip_slit_vertices.begin(), face.lower_lip_slit_vertices.end());
  for (const auto& t : face.mesh.triangles) {
    bool has_upper = false, has_lower = false;
    for (int k = 0; k < 3; ++k) has_upper |= upper.count(t[k]) > 0, has_lower |= lower.count(t[k]) > 0;
    EXPECT_FALSE(has_upper && has_lower);
  }
  // The lips part in the middle (the slit has width when the jaw is at rest).
  const Eigen::Vector3f up = face.landmarks.Position("upper_lip_inner");
  const Eigen::Vector3f lo = face.landmarks.Position("lower_lip_inner");
  EXPECT_GT(up.y() - lo.y(), 1.0f);
  EXPECT_LT(up.y() - lo.y(), 4.0f);
}

TEST(FaceGenerator, EyeballsSeenThroughTheLids) {
  // A ray straight into the face at each pupil meets the eyeball first (the opening is open).
  const GeneratedFace& face = DefaultFace();
  for (const char* side : {"l", "r"}) {
    const int pupil = face.landmarks.Get(std::string("pupil_") + side).vertex;
    const Eigen::Vector3f p = face.mesh.positions_mm[pupil];
    float nearest_skin_in_front = 1e9f;
    for (int v = 0; v < face.mesh.VertexCount(); ++v)
      if (face.regions[v] == FaceRegion::kSkin && (face.mesh.positions_mm[v].head<2>() - p.head<2>()).norm() < 1.0f &&
          face.mesh.positions_mm[v].z() > p.z())
        nearest_skin_in_front = std::min(nearest_skin_in_front, face.mesh.positions_mm[v].z() - p.z());
    EXPECT_EQ(nearest_skin_in_front, 1e9f) << side;
  }
}

TEST(FaceGenerator, ResolutionOptionsAreChecked) {
  FaceGeneratorOptions bad;
  bad.columns = 3;
  EXPECT_THROW(GenerateDefaultFace(bad), Error);
  FaceGeneratorOptions coarse;
  coarse.columns = 64;
  coarse.rows = 64;
  const GeneratedFace small = GenerateDefaultFace(coarse);
  EXPECT_LT(small.mesh.VertexCount(), DefaultFace().mesh.VertexCount());
  EXPECT_TRUE(AnalyseTopology(small.mesh).IsManifold());
  EXPECT_TRUE(AnalyseTopology(small.mesh).IsConsistentlyOriented());
}

TEST(FaceGenerator, CommittedAssetMatchesAFreshGeneration) {
  const std::string path = std::string(FACECAP_SOURCE_DIR) + "/assets/faces/default_face.obj";
  ASSERT_TRUE(std::filesystem::exists(path)) << path;
  const Mesh committed = LoadMesh(path, {MeshUnits::kMillimetres});
  const Mesh& fresh = DefaultFace().mesh;
  ASSERT_EQ(committed.VertexCount(), fresh.VertexCount());
  ASSERT_EQ(committed.TriangleCount(), fresh.TriangleCount());
  float max_err = 0;
  for (int v = 0; v < fresh.VertexCount(); ++v)
    max_err = std::max(max_err, (committed.positions_mm[v] - fresh.positions_mm[v]).norm());
  EXPECT_LT(max_err, 0.01f);
  const FaceLandmarks lm = LoadLandmarks(std::string(FACECAP_SOURCE_DIR) + "/assets/faces/default_face_landmarks.json");
  EXPECT_EQ(lm.by_name.size(), DefaultFace().landmarks.by_name.size());
  EXPECT_NEAR((lm.Position("nose_tip") - DefaultFace().landmarks.Position("nose_tip")).norm(), 0.0f, 0.01f);
}

// assets/markers/default_12.json: the paper's 12 markers with 4 anchors, on the default face.
TEST(DefaultMarkerLayout, TwelveMarkersOnTheFaceSurface) {
  const std::string path = std::string(FACECAP_SOURCE_DIR) + "/assets/markers/default_12.json";
  std::ifstream in(path);
  ASSERT_TRUE(in) << path;
  nlohmann::json j;
  in >> j;
  EXPECT_EQ(j["name"], "default-12");
  EXPECT_EQ(j["units"], "mm");
  ASSERT_EQ(j["markers"].size(), 12u);
  std::map<std::string, Eigen::Vector3f> pos;
  std::set<std::string> anchors;
  const Mesh& mesh = DefaultFace().mesh;
  for (const auto& m : j["markers"]) {
    const std::string name = m["name"];
    const Eigen::Vector3f p(m["position_mm"][0].get<float>(), m["position_mm"][1].get<float>(),
                            m["position_mm"][2].get<float>());
    pos[name] = p;
    if (m["anchor"].get<bool>()) anchors.insert(name);
    float nearest = 1e9f;
    for (int v = 0; v < mesh.VertexCount(); ++v)
      if (DefaultFace().regions[v] == FaceRegion::kSkin) nearest = std::min(nearest, (mesh.positions_mm[v] - p).norm());
    EXPECT_LT(nearest, 0.05f) << name << " is not on the face's surface";
  }
  EXPECT_EQ(anchors, (std::set<std::string>{"forehead", "eye_outer_l", "eye_outer_r", "nose_base"}));
  for (const char* n : {"brow", "cheek", "mouth", "eye_outer"}) {
    EXPECT_GT(pos[std::string(n) + "_l"].x(), 10.0f) << n;  // _l is the subject's left, +X
    EXPECT_NEAR(pos[std::string(n) + "_l"].x(), -pos[std::string(n) + "_r"].x(), 0.02f) << n;
  }
  EXPECT_GT(pos["upper_lip"].y(), pos["lower_lip"].y());
  EXPECT_GT(pos["nose_base"].y(), pos["upper_lip"].y());
  EXPECT_GT(pos["brow_l"].y(), pos["eye_outer_l"].y());
  EXPECT_GT(pos["forehead"].y(), pos["brow_l"].y());
}

TEST(FaceLandmarks, RoundTripAndBadFiles) {
  const std::string dir = std::string(FACECAP_TEST_TMP) + "/face_landmarks";
  std::filesystem::create_directories(dir);
  FaceLandmarks lm;
  lm.by_name["nose_tip"] = {Eigen::Vector3f(1, 2, 3), 7};
  SaveLandmarks(lm, "test", dir + "/ok.json");
  const FaceLandmarks back = LoadLandmarks(dir + "/ok.json");
  EXPECT_EQ(back.Get("nose_tip").vertex, 7);
  EXPECT_FLOAT_EQ(back.Position("nose_tip").z(), 3.0f);
  EXPECT_THROW(back.Get("no_such"), Error);
  EXPECT_THROW(LoadLandmarks(dir + "/missing.json"), Error);
  auto write = [&](const std::string& name, const std::string& text) {
    std::ofstream(dir + "/" + name) << text;
    return dir + "/" + name;
  };
  EXPECT_THROW(LoadLandmarks(write("bad1.json", "{not json")), Error);
  EXPECT_THROW(LoadLandmarks(write("bad2.json", R"({"landmarks":{"a":{"position_mm":[1,2]}}})")), Error);
  try {
    LoadLandmarks(write("bad3.json", R"({"landmarks":{"chin":{"vertex":3}}})"));
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("chin"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("position_mm"), std::string::npos);
  }
}

}  // namespace
}  // namespace facecap::face
