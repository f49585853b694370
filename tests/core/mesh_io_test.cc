#include "facecap/core/mesh_io.h"

#include <gtest/gtest.h>

#include <sys/resource.h>

#include <cmath>
#include <csignal>
#include <filesystem>

#include "facecap/core/error.h"
#include "test_util.h"

namespace facecap {
namespace {

using testing::ScratchDir;
using testing::WriteText;

// A unit square as one quad, 100 mm across.
const char* kQuadObj = "v 0 0 0\nv 100 0 0\nv 100 100 0\nv 0 100 0\nf 1 2 3 4\n";

std::string ErrorOf(const std::string& path, const MeshLoadOptions& options = {}) {
  try {
    LoadMesh(path, options);
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST(LoadMesh, QuadIsSplitIntoTwoTriangles) {
  const std::string dir = ScratchDir("mesh_io_quad");
  WriteText(dir + "/quad.obj", kQuadObj);
  MeshLoadReport report;
  const Mesh mesh = LoadMesh(dir + "/quad.obj", {}, &report);
  EXPECT_EQ(mesh.VertexCount(), 4);
  EXPECT_EQ(mesh.TriangleCount(), 2);
  EXPECT_EQ(report.quads_split, 1);
  EXPECT_EQ(report.units_detected, MeshUnits::kMillimetres);
  EXPECT_FLOAT_EQ(report.bounds_mm.Size().x(), 100.f);
}

TEST(LoadMesh, ReadsPlyOffAndStl) {
  const std::string dir = ScratchDir("mesh_io_formats");
  WriteText(dir + "/t.off", "OFF\n3 1 0\n0 0 0\n100 0 0\n0 100 0\n3 0 1 2\n");
  WriteText(dir + "/t.ply",
            "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
            "property float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n"
            "0 0 0\n100 0 0\n0 100 0\n3 0 1 2\n");
  WriteText(dir + "/t.stl",
            "solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 100 0 0\nvertex 0 100 0\n"
            "endloop\nendfacet\nendsolid t\n");
  for (const char* name : {"t.off", "t.ply", "t.stl"}) {
    const Mesh mesh = LoadMesh(dir + "/" + name);
    EXPECT_EQ(mesh.TriangleCount(), 1) << name;
    EXPECT_EQ(mesh.VertexCount(), 3) << name;
  }
}

TEST(LoadMesh, UnitsAreDetectedAndCanBeForced) {
  const std::string dir = ScratchDir("mesh_io_units");
  // 20 units across: read as centimetres -> 200 mm.
  WriteText(dir + "/cm.obj", "v 0 0 0\nv 20 0 0\nv 0 20 0\nf 1 2 3\n");
  MeshLoadReport report;
  LoadMesh(dir + "/cm.obj", {}, &report);
  EXPECT_EQ(report.units_detected, MeshUnits::kCentimetres);
  EXPECT_FLOAT_EQ(report.bounds_mm.Size().x(), 200.f);
  // 0.2 units across: metres.
  WriteText(dir + "/m.obj", "v 0 0 0\nv 0.2 0 0\nv 0 0.2 0\nf 1 2 3\n");
  LoadMesh(dir + "/m.obj", {}, &report);
  EXPECT_EQ(report.units_detected, MeshUnits::kMetres);
  EXPECT_NEAR(report.bounds_mm.Size().x(), 200.f, 1e-3);
  // Forced millimetres with an extra scale of 2.
  MeshLoadOptions forced;
  forced.units = MeshUnits::kMillimetres;
  forced.extra_scale = 2.0;
  const Mesh mesh = LoadMesh(dir + "/cm.obj", forced, &report);
  EXPECT_FLOAT_EQ(mesh.positions_mm[1].x(), 40.f);
}

TEST(LoadMesh, BadInputGetsAMessageNamingTheFile) {
  const std::string dir = ScratchDir("mesh_io_bad");
  EXPECT_NE(ErrorOf(dir + "/missing.obj").find("missing.obj: no such file"), std::string::npos);
  WriteText(dir + "/empty.obj", "");
  EXPECT_NE(ErrorOf(dir + "/empty.obj").find("empty"), std::string::npos);
  WriteText(dir + "/points.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\n");
  EXPECT_NE(ErrorOf(dir + "/points.obj").find("no faces"), std::string::npos);
  WriteText(dir + "/garbage.ply", std::string("ply\nformat binary_little_endian 1.0\n\x01\x02\xff", 40));
  EXPECT_NE(ErrorOf(dir + "/garbage.ply").find("garbage.ply"), std::string::npos);
  EXPECT_NE(ErrorOf(dir + "/garbage.ply").find("no end_header"), std::string::npos);
  WriteText(dir + "/short.ply",
            "ply\nformat binary_little_endian 1.0\nelement vertex 1000\nproperty float x\n"
            "property float y\nproperty float z\nend_header\n\x01\x02");
  EXPECT_NE(ErrorOf(dir + "/short.ply").find("truncated"), std::string::npos);
  WriteText(dir + "/nan.off", "OFF\n3 1 0\n0 0 0\nnan 0 0\n0 1 0\n3 0 1 2\n");
  EXPECT_NE(ErrorOf(dir + "/nan.off").find("nan.off: line 4"), std::string::npos) << ErrorOf(dir + "/nan.off");
  // Faces that are points or lines (every vertex at one place, or on one line): no surface at all.
  WriteText(dir + "/point.obj", "v 1 2 3\nv 1 2 3\nv 1 2 3\nf 1 2 3\nf 3 2 1\n");
  EXPECT_NE(ErrorOf(dir + "/point.obj").find("point.obj: every face of the mesh has zero area"), std::string::npos)
      << ErrorOf(dir + "/point.obj");
  WriteText(dir + "/line.obj", "v 0 0 0\nv 1 0 0\nv 2 0 0\nv 3 0 0\nf 1 2 3\nf 2 3 4\n");
  EXPECT_NE(ErrorOf(dir + "/line.obj").find("zero area"), std::string::npos) << ErrorOf(dir + "/line.obj");
  WriteText(dir + "/one_real_face.obj", "v 0 0 0\nv 1 0 0\nv 2 0 0\nv 0 1 0\nf 1 2 3\nf 1 2 4\n");
  EXPECT_EQ(LoadMesh(dir + "/one_real_face.obj").TriangleCount(), 2);  // one face with area is a surface
  WriteText(dir + "/inf.obj", "v 0 0 0\nv 1e39 0 0\nv 0 1 0\nf 1 2 3\n");
  EXPECT_NE(ErrorOf(dir + "/inf.obj").find("inf.obj: line 2"), std::string::npos);
  WriteText(dir + "/short.obj", "v 0 0\nf 1 1 1\n");
  EXPECT_NE(ErrorOf(dir + "/short.obj").find("3 coordinates"), std::string::npos);
  WriteText(dir + "/bad.stl", std::string(84, '\0') + "xx");
  EXPECT_NE(ErrorOf(dir + "/bad.stl").find("damaged binary STL"), std::string::npos);
  WriteText(dir + "/mesh.fbx", "whatever");
  EXPECT_NE(ErrorOf(dir + "/mesh.fbx").find("unknown mesh format"), std::string::npos);
  EXPECT_NE(ErrorOf(dir).find("folder"), std::string::npos);
  WriteText(dir + "/ok.obj", kQuadObj);
  MeshLoadOptions bad_scale;
  bad_scale.extra_scale = 0;
  EXPECT_NE(ErrorOf(dir + "/ok.obj", bad_scale).find("scale"), std::string::npos);
}

// The hang: a 92 kB binary PLY whose vertex count wraps past 2^64 when multiplied by 12.
TEST(LoadMesh, HugeHeaderCountsAreRefusedBeforeAnyAllocation) {
  const std::string dir = ScratchDir("mesh_io_counts");
  const std::string header =
      "ply\nformat binary_little_endian 1.0\nelement vertex 1537228672809129302\nproperty float x\n"
      "property float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n";
  WriteText(dir + "/wrap.ply", header + std::string(92000, '\x01'));
  const std::string wrap = ErrorOf(dir + "/wrap.ply");
  EXPECT_NE(wrap.find("wrap.ply: line 3: element 'vertex' count 1537228672809129302 is beyond"), std::string::npos)
      << wrap;
  // Within the limit but more than the body holds (binary and ASCII), or not a count at all.
  WriteText(dir + "/many.ply",
            "ply\nformat binary_little_endian 1.0\nelement vertex 40000000\nproperty float x\nproperty float y\n"
            "property float z\nend_header\n" +
                std::string(1000, '\0'));
  EXPECT_NE(ErrorOf(dir + "/many.ply").find("truncated PLY file"), std::string::npos) << ErrorOf(dir + "/many.ply");
  WriteText(dir + "/faces.ply",
            "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
            "element face 99999999\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n");
  EXPECT_NE(ErrorOf(dir + "/faces.ply").find("truncated PLY file"), std::string::npos) << ErrorOf(dir + "/faces.ply");
  WriteText(dir + "/neg.ply", "ply\nformat ascii 1.0\nelement vertex -3\nend_header\n");
  EXPECT_NE(ErrorOf(dir + "/neg.ply").find("malformed element 'vertex' count '-3'"), std::string::npos)
      << ErrorOf(dir + "/neg.ply");
  WriteText(dir + "/big.off", "OFF\n18446744073709551617 1 0\n0 0 0\n");
  EXPECT_NE(ErrorOf(dir + "/big.off").find("beyond facecap's limit"), std::string::npos) << ErrorOf(dir + "/big.off");
  WriteText(dir + "/many.off", "OFF\n3000000 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n");
  EXPECT_NE(ErrorOf(dir + "/many.off").find("truncated OFF file"), std::string::npos) << ErrorOf(dir + "/many.off");
}

// The silent loss: faces naming vertices that do not exist were dropped without a word.
TEST(LoadMesh, OutOfRangeFacesAreRefusedWithTheirCount) {
  const std::string dir = ScratchDir("mesh_io_faces");
  std::string obj = kQuadObj;
  for (int i = 0; i < 347; ++i) obj += "f 1 2 " + std::to_string(5 + i) + "\n";
  WriteText(dir + "/range.obj", obj);
  const std::string range = ErrorOf(dir + "/range.obj");
  EXPECT_NE(range.find("range.obj: 347 faces refer to vertices that do not exist (first at line 6: vertex 5 of 4)"),
            std::string::npos)
      << range;
  WriteText(dir + "/zero.obj", std::string(kQuadObj) + "f 0 1 2\n");
  EXPECT_NE(ErrorOf(dir + "/zero.obj").find("1 face refer"), std::string::npos) << ErrorOf(dir + "/zero.obj");
  WriteText(dir + "/word.obj", std::string(kQuadObj) + "f 1 x 2\n");
  EXPECT_NE(ErrorOf(dir + "/word.obj").find("line 6: face corner 'x'"), std::string::npos);
  WriteText(dir + "/range.off", "OFF\n3 2 0\n0 0 0\n100 0 0\n0 100 0\n3 0 1 2\n3 0 1 3\n");
  EXPECT_NE(ErrorOf(dir + "/range.off").find("1 face refer to vertices that do not exist (first at line 7: vertex 3"),
            std::string::npos)
      << ErrorOf(dir + "/range.off");
  WriteText(dir + "/range.ply",
            "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
            "element face 2\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n100 0 0\n0 100 0\n"
            "3 0 1 2\n3 0 1 -4\n");
  EXPECT_NE(ErrorOf(dir + "/range.ply").find("1 face refer"), std::string::npos) << ErrorOf(dir + "/range.ply");
  // Normal cases beside them: relative (negative) OBJ indices and v/t/n corners resolve.
  WriteText(dir + "/relative.obj",
            "v 0 0 0\nv 100 0 0\nv 100 100 0\nv 0 100 0\nvt 0 0\nvn 0 0 1\nf -4/1 -3/1 -2/1\nf 1//1 3//1 4//1\n");
  MeshLoadReport report;
  const Mesh mesh = LoadMesh(dir + "/relative.obj", {}, &report);
  EXPECT_EQ(mesh.TriangleCount(), 2);
  EXPECT_EQ(report.faces_dropped, 0);
}

// Inputs the fuzzers found (fuzz/corpus/mesh_*/regression-*): OpenMesh crashed or allocated
// without bound on them; facecap refuses each with a message.
TEST(LoadMesh, FuzzFoundInputsAreRefused) {
  const std::filesystem::path corpus = std::filesystem::path(FACECAP_SOURCE_DIR) / "fuzz" / "corpus";
  int checked = 0;
  for (const char* kind : {"mesh_obj", "mesh_ply", "mesh_off", "mesh_stl"}) {
    if (!std::filesystem::exists(corpus / kind)) continue;
    for (const auto& entry : std::filesystem::directory_iterator(corpus / kind)) {
      if (entry.path().filename().string().rfind("regression-", 0) != 0) continue;
      EXPECT_NE(ErrorOf(entry.path().string()), "") << entry.path();
      ++checked;
    }
  }
  EXPECT_GE(checked, 2);
  const std::string dir = ScratchDir("mesh_io_headers");
  // fuzz/mesh_off: an empty header made OpenMesh reserve gigabytes (a vague "out of memory").
  WriteText(dir + "/empty.off", "OFF 0 0 ");
  EXPECT_NE(ErrorOf(dir + "/empty.off").find("empty.off: line 1: malformed edge count ''"), std::string::npos)
      << ErrorOf(dir + "/empty.off");
  WriteText(dir + "/zero.off", "OFF\n0 0 0\n");
  EXPECT_NE(ErrorOf(dir + "/zero.off").find("declares 0 vertices and 0 faces"), std::string::npos)
      << ErrorOf(dir + "/zero.off");
  // fuzz/mesh_off: a face of no corners let OpenMesh read the next number as billions of corners.
  WriteText(dir + "/corners.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n0 10688888888888888888800\n");
  EXPECT_NE(ErrorOf(dir + "/corners.off").find("line 6: a face needs at least 3 corners (this one has 0)"),
            std::string::npos)
      << ErrorOf(dir + "/corners.off");
  WriteText(dir + "/binary.off", "OFF BINARY\n3 1 0\n");
  EXPECT_NE(ErrorOf(dir + "/binary.off").find("binary OFF is not supported"), std::string::npos);
  WriteText(dir + "/magic.off", "3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n");
  EXPECT_NE(ErrorOf(dir + "/magic.off").find("not an OFF header"), std::string::npos);
  WriteText(dir + "/early.ply", "ply\nformat ascii 1.0\nproperty float x\nend_header\n");
  EXPECT_NE(ErrorOf(dir + "/early.ply").find("line 3: malformed PLY header (a property before any element)"),
            std::string::npos)
      << ErrorOf(dir + "/early.ply");
  WriteText(dir + "/type.ply", "ply\nformat ascii 1.0\nelement vertex 1\nproperty flaot x\nend_header\n0\n");
  EXPECT_NE(ErrorOf(dir + "/type.ply").find("property type 'flaot'"), std::string::npos) << ErrorOf(dir + "/type.ply");
}

TEST(SaveObj, RoundTripsAndNeverLeavesAHalfFile) {
  const std::string dir = ScratchDir("mesh_io_save");
  WriteText(dir + "/in.obj", kQuadObj);
  const Mesh mesh = LoadMesh(dir + "/in.obj");
  SaveObj(mesh, dir + "/out.obj");
  const Mesh back = LoadMesh(dir + "/out.obj");
  ASSERT_EQ(back.VertexCount(), mesh.VertexCount());
  ASSERT_EQ(back.TriangleCount(), mesh.TriangleCount());
  for (int i = 0; i < mesh.VertexCount(); ++i) EXPECT_LT((back.positions_mm[i] - mesh.positions_mm[i]).norm(), 1e-5f);
  for (int i = 0; i < mesh.TriangleCount(); ++i) EXPECT_EQ(back.triangles[i], mesh.triangles[i]);
  EXPECT_THROW(SaveObj(mesh, dir + "/no/such/folder/out.obj"), Error);
}

TEST(SaveObj, FullDiskFailsWithAMessageAndKeepsThePreviousFile) {
  // A file size limit makes writes fail exactly as a full disk does (EFBIG instead of ENOSPC).
  const std::string dir = ScratchDir("mesh_io_full");
  WriteText(dir + "/in.obj", kQuadObj);
  Mesh big = LoadMesh(dir + "/in.obj");
  for (int i = 0; i < 5000; ++i) big.positions_mm.emplace_back(i, i, i);
  SaveObj(LoadMesh(dir + "/in.obj"), dir + "/out.obj");
  const auto before = std::filesystem::file_size(dir + "/out.obj");
  std::signal(SIGXFSZ, SIG_IGN);
  rlimit old_limit{};
  getrlimit(RLIMIT_FSIZE, &old_limit);
  rlimit small = old_limit;
  small.rlim_cur = 4096;
  setrlimit(RLIMIT_FSIZE, &small);
  std::string message;
  try {
    SaveObj(big, dir + "/out.obj");
  } catch (const Error& e) {
    message = e.what();
  }
  setrlimit(RLIMIT_FSIZE, &old_limit);
  EXPECT_NE(message.find("write failed"), std::string::npos) << message;
  EXPECT_EQ(std::filesystem::file_size(dir + "/out.obj"), before);  // the old file is intact
  EXPECT_FALSE(std::filesystem::exists(dir + "/out.obj.tmp"));
}

TEST(LoadMesh, LicensedScannedFaceInCentimetres) {
  const std::string path = std::string(FACECAP_SHARED_DIR) + "/meshes/ict_neutral.obj";
  if (!std::filesystem::exists(path)) GTEST_SKIP() << "no " << path;
  MeshLoadReport report;
  const Mesh mesh = LoadMesh(path, {}, &report);
  EXPECT_EQ(report.units_detected, MeshUnits::kCentimetres);
  EXPECT_GT(mesh.TriangleCount(), 1000);
  const float height = report.bounds_mm.Size().y();
  EXPECT_GT(height, 150.f);  // a head, in millimetres
  EXPECT_LT(height, 500.f);
}

}  // namespace
}  // namespace facecap
