#include "facecap/perform/face_loading.h"

#include <gtest/gtest.h>

#include <filesystem>

#include "facecap/core/error.h"
#include "facecap/core/mesh_io.h"

namespace facecap::perform {
namespace {

TEST(FaceLoading, DefaultsAreTheDefaultFaceAndRig) {
  const auto model = LoadFaceModel();
  EXPECT_EQ(model->DofCount(), 44);  // the default rig: 43 muscles (the paper's 17 first) + the jaw
  EXPECT_EQ(model->DofName(model->JawDof()), "jaw");
  EXPECT_EQ(model->rest().VertexCount(), LoadMesh(DefaultFaceMeshPath(), {MeshUnits::kMillimetres}).VertexCount());
}

TEST(FaceLoading, AMeshWithoutARigGetsTheDefaultRigCarriedOntoIt) {
  std::filesystem::create_directories(FACECAP_TEST_TMP);
  Mesh mesh = LoadMesh(DefaultFaceMeshPath(), {MeshUnits::kMillimetres});
  for (auto& p : mesh.positions_mm) p = 0.9f * p + Eigen::Vector3f(0, 5, 0);
  const std::string path = std::string(FACECAP_TEST_TMP) + "/smaller_face.obj";
  SaveObj(mesh, path);
  const auto model = LoadFaceModel(path);
  EXPECT_NE(model->rig().name.find("transferred"), std::string::npos);
  for (int d = 0; d < model->DofCount(); ++d) EXPECT_FALSE(model->AffectedVertices(d).empty()) << model->DofName(d);
  // An explicit rig is used as given.
  const auto given = LoadFaceModel(path, DefaultRigPath());
  EXPECT_EQ(given->rig().name.find("transferred"), std::string::npos);
}

TEST(FaceLoading, MissingFilesAreNamed) {
  try {
    LoadFaceModel("/no/such/face.obj");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("/no/such/face.obj"), std::string::npos) << e.what();
  }
  EXPECT_THROW(LoadFaceModel("", "/no/such/rig.json"), Error);
}

}  // namespace
}  // namespace facecap::perform
