#include "facecap/perform/static_sphere_fit.h"

#include <gtest/gtest.h>

#include <cmath>

#include "facecap/core/error.h"
#include "facecap/core/mesh_io.h"
#include "facecap/face/muscle_models.h"
#include "facecap/perform/face_loading.h"

namespace facecap::perform {
namespace {

// Appends a latitude-longitude sphere shell (its own connected part) of `radius_mm` at `centre`.
void AddShell(Mesh* m, const Eigen::Vector3f& centre, float radius_mm) {
  const int base = m->VertexCount(), rings = 12, sectors = 16;
  for (int i = 0; i <= rings; ++i)
    for (int j = 0; j < sectors; ++j) {
      const float th = static_cast<float>(M_PI) * i / rings, ph = 2.f * static_cast<float>(M_PI) * j / sectors;
      m->positions_mm.push_back(
          centre + radius_mm * Eigen::Vector3f(std::sin(th) * std::cos(ph), std::sin(th) * std::sin(ph), std::cos(th)));
    }
  for (int i = 0; i < rings; ++i)
    for (int j = 0; j < sectors; ++j) {
      const int a = base + i * sectors + j, b = base + i * sectors + (j + 1) % sectors;
      m->triangles.push_back({a, a + sectors, b});
      m->triangles.push_back({b, a + sectors, b + sectors});
    }
}

// Appends a square grid in the plane z = z_mm, `half_mm` either side of the origin, 1 mm apart.
void AddSkin(Mesh* m, float z_mm, int half_mm) {
  const int base = m->VertexCount(), n = 2 * half_mm + 1;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      m->positions_mm.emplace_back(static_cast<float>(j - half_mm), static_cast<float>(i - half_mm), z_mm);
  for (int i = 0; i + 1 < n; ++i)
    for (int j = 0; j + 1 < n; ++j) {
      const int a = base + i * n + j;
      m->triangles.push_back({a, a + 1, a + n});
      m->triangles.push_back({a + 1, a + n + 1, a + n});
    }
}

face::MuscleRig RigWithSphere(float radius_mm) {
  face::MuscleRig rig;
  face::StaticSphere s;
  s.name = "eyeball";
  s.radius_mm = radius_mm;
  rig.static_spheres.push_back(s);
  return rig;
}

// Triangles with some but not all vertices pinned by the rig's spheres.
int Straddling(const Mesh& m, const face::MuscleRig& rig) {
  int n = 0;
  for (const auto& t : m.triangles) {
    const int pinned = face::IsStatic(rig, m.positions_mm[t(0)]) + face::IsStatic(rig, m.positions_mm[t(1)]) +
                       face::IsStatic(rig, m.positions_mm[t(2)]);
    n += pinned == 1 || pinned == 2;
  }
  return n;
}

TEST(StaticSphereFit, PinsTheEyeballAndTheSkinRestingOnIt) {
  Mesh m;
  AddShell(&m, Eigen::Vector3f::Zero(), 10.f);
  AddSkin(&m, 10.2f, 20);                     // a lid 0.2 mm off the eyeball's pole
  face::MuscleRig rig = RigWithSphere(12.f);  // warped too big: it cuts the skin
  const int cut_before = Straddling(m, rig);
  EXPECT_GT(cut_before, 50);
  const auto fits = FitStaticSpheresToMesh(&rig, m);
  ASSERT_EQ(fits.size(), 1u);
  EXPECT_EQ(fits[0].pinned_parts, 1);
  EXPECT_NEAR(rig.static_spheres[0].radius_mm, 10.3, 1e-5);  // the shell's radius + the margin
  EXPECT_DOUBLE_EQ(fits[0].warped_radius_mm, 12.0);
  // Pinned: the shell's 13 x 16 vertices, and the skin within 10.3 mm of the centre:
  // (x, y) on the 1 mm grid with x^2 + y^2 < 10.3^2 - 10.2^2 = 2.05, i.e. 9 vertices.
  EXPECT_EQ(fits[0].pinned_vertices, 13 * 16 + 9);
  EXPECT_LT(Straddling(m, rig), cut_before);
}

TEST(StaticSphereFit, WithoutAnEyeballNothingIsPinned) {
  Mesh m;
  AddSkin(&m, 6.f, 20);  // one connected skin crossing the warped sphere
  face::MuscleRig rig = RigWithSphere(12.f);
  const auto fits = FitStaticSpheresToMesh(&rig, m);
  EXPECT_EQ(fits[0].pinned_parts, 0);
  EXPECT_EQ(fits[0].pinned_vertices, 0);
  EXPECT_NEAR(rig.static_spheres[0].radius_mm, 6.0 - 0.3, 1e-5);  // just short of the nearest skin
  EXPECT_EQ(Straddling(m, rig), 0);
  EXPECT_GT(rig.static_spheres[0].radius_mm, 0.0);  // Validate wants a positive radius
  // Skin through the very centre: the radius stays positive and pins nothing but that vertex.
  Mesh flat;
  AddSkin(&flat, 0.f, 5);
  face::MuscleRig r2 = RigWithSphere(3.f);
  EXPECT_LE(FitStaticSpheresToMesh(&r2, flat)[0].pinned_vertices, 1);
  EXPECT_GT(r2.static_spheres[0].radius_mm, 0.0);
}

TEST(StaticSphereFit, OnTheDefaultFaceTheEyeballsStayPinnedAsRigged) {
  const Mesh face = LoadMesh(DefaultFaceMeshPath(), {MeshUnits::kMillimetres});
  const face::MuscleRig rig = face::LoadMuscleRig(DefaultRigPath());
  face::MuscleRig fitted = rig;
  const auto fits = FitStaticSpheresToMesh(&fitted, face);
  ASSERT_EQ(fits.size(), 2u);
  int same = 0, before = 0;
  for (const auto& p : face.positions_mm) {
    before += face::IsStatic(rig, p);
    same += face::IsStatic(rig, p) == face::IsStatic(fitted, p);
  }
  for (const auto& f : fits) {
    EXPECT_EQ(f.pinned_parts, 1) << f.name;                        // the eyeball shell
    EXPECT_NEAR(f.radius_mm, f.warped_radius_mm, 0.15) << f.name;  // the cornea reaches 13.26 mm
  }
  EXPECT_GT(before, 1600);
  std::printf("%d of %d vertices pinned alike (%d pinned by the rig)\n", same, face.VertexCount(), before);
  EXPECT_GE(same, face.VertexCount() - 20);  // the rig's own spheres already fit its face
}

TEST(StaticSphereFit, RejectsBadInput) {
  face::MuscleRig rig = RigWithSphere(10.f);
  Mesh m;
  AddSkin(&m, 5.f, 3);
  EXPECT_THROW(FitStaticSpheresToMesh(nullptr, m), Error);
  EXPECT_THROW(FitStaticSpheresToMesh(&rig, Mesh{}), Error);
  StaticSphereFitOptions bad;
  bad.reach = 0.5;
  EXPECT_THROW(FitStaticSpheresToMesh(&rig, m, bad), Error);
  bad = {};
  bad.margin_mm = -1;
  EXPECT_THROW(FitStaticSpheresToMesh(&rig, m, bad), Error);
  Mesh broken = m;
  broken.triangles.push_back({0, 1, 999});
  EXPECT_THROW(ConnectedParts(broken), Error);
}

TEST(StaticSphereFit, ConnectedPartsLabelsEachPart) {
  Mesh m;
  AddShell(&m, Eigen::Vector3f(50, 0, 0), 5.f);
  AddSkin(&m, 0.f, 2);
  m.positions_mm.emplace_back(100, 100, 100);  // a stray vertex is a part of its own
  int parts = 0;
  const auto label = ConnectedParts(m, &parts);
  EXPECT_EQ(parts, 3);
  EXPECT_EQ(label.front(), 0);
  EXPECT_EQ(label[13 * 16], 1);
  EXPECT_EQ(label.back(), 2);
}

}  // namespace
}  // namespace facecap::perform
