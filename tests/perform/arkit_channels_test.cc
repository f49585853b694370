// The ARKit channels (perform/arkit_channels.h): the 52 names, and the mapping from the solved
// default face: each muscle alone drives its documented channels, the jaw drives jawOpen, marker
// residuals drive the channels the rig cannot (jawLeft, mouthLeft, cheekPuff ...), eyelid markers
// drive blinks; bad sizes throw.
#include "facecap/perform/arkit_channels.h"

#include <gtest/gtest.h>

#include <random>
#include <set>

#include "default_face_fixture.h"
#include "facecap/core/error.h"

namespace facecap::perform {
namespace {

using testing::Face;

double Channel(const ArkitValues& v, const char* name) { return v[*ArkitChannelIndex(name)]; }

Correspondences DefaultCorrespondences() {
  Correspondences c(Face().marker_names);
  for (size_t i = 0; i < Face().marker_vertices.size(); ++i) c.Set(static_cast<int>(i), Face().marker_vertices[i]);
  return c;
}

// The targets a perfectly tracked face gives: each marker's vertex at `dofs`, plus `extra` offsets.
std::vector<Eigen::Vector3d> TargetsAt(const Eigen::VectorXd& dofs,
                                       const std::map<std::string, Eigen::Vector3d>& extra = {}) {
  std::vector<Eigen::Vector3f> p;
  const std::vector<double> d(dofs.data(), dofs.data() + dofs.size());
  Face().model->DeformVertices(d, Face().marker_vertices, &p);
  std::vector<Eigen::Vector3d> t;
  for (size_t i = 0; i < p.size(); ++i) {
    t.push_back(p[i].cast<double>());
    const auto it = extra.find(Face().marker_names[i]);
    if (it != extra.end()) t.back() += it->second;
  }
  return t;
}

TEST(ArkitChannels, FiftyTwoUniqueNamesInApplesOrder) {
  const auto& names = ArkitChannelNames();
  EXPECT_EQ(names.front(), "eyeBlinkLeft");
  EXPECT_EQ(names[17], "jawOpen");
  EXPECT_EQ(names.back(), "tongueOut");
  EXPECT_EQ(std::set<std::string>(names.begin(), names.end()).size(), 52u);
  EXPECT_EQ(ArkitChannelIndex("EyeBlinkLeft"), 0);
  EXPECT_EQ(ArkitChannelIndex("eye_blink_left"), 0);
  EXPECT_EQ(ArkitChannelIndex("JAWOPEN"), 17);
  EXPECT_EQ(ArkitChannelIndex("mouthSmile_L"), *ArkitChannelIndex("mouthSmileLeft"));
  EXPECT_EQ(ArkitChannelIndex("eyeBlink.R"), *ArkitChannelIndex("eyeBlinkRight"));
  EXPECT_EQ(ArkitChannelIndex("browInnerUp_R"), *ArkitChannelIndex("browInnerUp"));
  EXPECT_FALSE(ArkitChannelIndex("smile"));
  EXPECT_FALSE(ArkitChannelIndex("_L"));
  EXPECT_FALSE(ArkitChannelIndex(""));
  EXPECT_EQ(LiveLinkName("mouthSmileLeft"), "MouthSmileLeft");
}

TEST(ArkitChannels, EachMuscleAloneDrivesItsDocumentedChannels) {
  const auto& model = *Face().model;
  const ArkitMapper mapper(model, DefaultCorrespondences());
  for (const auto& [channel, terms] : ArkitMuscleRules())
    for (const auto& term : terms) {
      const int d = model.FindDof(term.muscle);
      ASSERT_GE(d, 0) << term.muscle << " is not in the default rig";
      Eigen::VectorXd dofs = Eigen::VectorXd::Zero(model.DofCount());
      dofs[d] = 0.6;
      const ArkitValues v = mapper.Map(dofs, TargetsAt(dofs));
      EXPECT_NEAR(v[channel], std::min(1.0, 0.6 * term.weight), 1e-9)
          << term.muscle << " -> " << ArkitChannelNames()[channel];
      // A perfectly explained face leaves the marker-driven channels at 0.
      EXPECT_NEAR(Channel(v, "jawLeft"), 0.0, 1e-6);
      EXPECT_NEAR(Channel(v, "cheekPuff"), 0.0, 1e-6);
    }
  Eigen::VectorXd dofs = Eigen::VectorXd::Zero(model.DofCount());
  dofs[model.FindDof("zygomatic_major_l")] = 0.8;
  const ArkitValues v = mapper.Map(dofs, TargetsAt(dofs));
  EXPECT_NEAR(Channel(v, "mouthSmileLeft"), 0.8, 1e-9);
  EXPECT_NEAR(Channel(v, "mouthSmileRight"), 0.0, 1e-12);  // the subject's left is ARKit's Left
  EXPECT_NEAR(Channel(v, "eyeBlinkLeft"), 0.0, 1e-12);     // no eyelid markers in the default layout
}

TEST(ArkitChannels, JawAngleMapsToJawOpenOverItsRange) {
  const auto& model = *Face().model;
  const ArkitMapper mapper(model, DefaultCorrespondences());
  const int jaw = model.JawDof();
  for (double fraction : {0.0, 0.25, 0.5, 1.0}) {
    Eigen::VectorXd dofs = Eigen::VectorXd::Zero(model.DofCount());
    dofs[jaw] = fraction * model.DofMax(jaw);
    EXPECT_NEAR(Channel(mapper.Map(dofs, TargetsAt(dofs)), "jawOpen"), fraction, 1e-9);
  }
  Eigen::VectorXd closed = Eigen::VectorXd::Zero(model.DofCount());
  closed[jaw] = model.DofMin(jaw);  // clenched past rest: clamped to 0
  EXPECT_EQ(Channel(mapper.Map(closed, TargetsAt(closed)), "jawOpen"), 0.0);
}

TEST(ArkitChannels, MarkerResidualsDriveWhatTheRigCannot) {
  const auto& model = *Face().model;
  const ArkitMapper mapper(model, DefaultCorrespondences());
  std::mt19937 rng(3);
  for (int seed = 0; seed < 4; ++seed) {
    const Eigen::VectorXd dofs = testing::TrueDofs(model, 10 + seed);
    // The lower lip 3 mm to the subject's left of where the muscles put it: half a full jawLeft.
    ArkitValues v = mapper.Map(dofs, TargetsAt(dofs, {{"lower_lip", {3, 0, 0}}}));
    EXPECT_NEAR(Channel(v, "jawLeft"), 0.5, 1e-4);
    EXPECT_NEAR(Channel(v, "jawRight"), 0.0, 1e-9);
    // Both lips and corners 3 mm to the subject's right: mouthRight 0.5, the jaw not sideways.
    const Eigen::Vector3d right(-3, 0, 0);
    v = mapper.Map(
        dofs, TargetsAt(dofs, {{"lower_lip", right}, {"upper_lip", right}, {"mouth_l", right}, {"mouth_r", right}}));
    EXPECT_NEAR(Channel(v, "mouthRight"), 0.5, 1e-4);
    EXPECT_NEAR(Channel(v, "jawLeft") + Channel(v, "jawRight"), 0.0, 1e-4);
    // Cheeks pushed 2 mm out of the face: cheekPuff 0.5.
    v = mapper.Map(dofs, TargetsAt(dofs, {{"cheek_l", {0, 0, 2}}, {"cheek_r", {0, 0, 2}}}));
    EXPECT_NEAR(Channel(v, "cheekPuff"), 0.5, 1e-4);
    // Far beyond full scale: clamped to 1.
    v = mapper.Map(dofs, TargetsAt(dofs, {{"lower_lip", {0, 0, 40}}}));
    EXPECT_EQ(Channel(v, "jawForward"), 1.0);
    for (double x : v) EXPECT_TRUE(x >= 0.0 && x <= 1.0);
  }
}

TEST(ArkitChannels, EyelidMarkersDriveBlinkAndWide) {
  const auto& model = *Face().model;
  // A layout with eyelid markers on the left eye: two vertices 10 mm apart vertically near the eye.
  const Eigen::Vector3f eye(33.0f, 29.6f, 80.0f);
  int up = 0, lo = 0;
  for (int v = 0; v < model.rest().VertexCount(); ++v) {
    const auto& p = model.rest().positions_mm[v];
    if ((p - (eye + Eigen::Vector3f(0, 5, 0))).norm() <
        (model.rest().positions_mm[up] - (eye + Eigen::Vector3f(0, 5, 0))).norm())
      up = v;
    if ((p - (eye - Eigen::Vector3f(0, 5, 0))).norm() <
        (model.rest().positions_mm[lo] - (eye - Eigen::Vector3f(0, 5, 0))).norm())
      lo = v;
  }
  Correspondences c({"eyelid_upper_l", "eyelid_lower_l", "lower_lip"});
  c.Set(0, up);
  c.Set(1, lo);
  c.Set(2, Face().marker_vertices[11]);
  const ArkitMapper mapper(model, c);
  EXPECT_TRUE(mapper.has_eyelid_markers());
  const Eigen::Vector3d pu = model.rest().positions_mm[up].cast<double>(),
                        pl = model.rest().positions_mm[lo].cast<double>();
  const Eigen::Vector3d mid = 0.5 * (pu + pl), half = 0.5 * (pu - pl);
  const Eigen::VectorXd rest = Eigen::VectorXd::Zero(model.DofCount());
  const Eigen::Vector3d lip = model.rest().positions_mm[Face().marker_vertices[11]].cast<double>();
  // Gap at 60 % of neutral: blink (1 - 0.6) / (1 - 0.2) = 0.5.
  ArkitValues v = mapper.Map(rest, {mid + 0.6 * half, mid - 0.6 * half, lip});
  EXPECT_NEAR(Channel(v, "eyeBlinkLeft"), 0.5, 1e-6);
  EXPECT_EQ(Channel(v, "eyeBlinkRight"), 0.0);
  v = mapper.Map(rest, {mid + 1.15 * half, mid - 1.15 * half, lip});
  EXPECT_NEAR(Channel(v, "eyeWideLeft"), 0.5, 1e-6);
  EXPECT_EQ(Channel(v, "eyeBlinkLeft"), 0.0);
  const auto driven = mapper.DrivenChannels();
  EXPECT_NE(std::find(driven.begin(), driven.end(), "eyeBlinkLeft"), driven.end());
  EXPECT_EQ(std::find(driven.begin(), driven.end(), "eyeBlinkRight"), driven.end());
}

// The 24-marker layout has upper lids only: the lid's drop below its rest vertex reads as a blink.
TEST(ArkitChannels, AnUpperLidAloneDrivesBlinkByItsDrop) {
  const auto& model = *Face().model;
  const Eigen::Vector3f lid(33.0f, 34.6f, 80.0f);
  int up = 0;
  for (int v = 0; v < model.rest().VertexCount(); ++v)
    if ((model.rest().positions_mm[v] - lid).norm() < (model.rest().positions_mm[up] - lid).norm()) up = v;
  Correspondences c({"upper_lid_l", "lower_lip"});
  c.Set(0, up);
  c.Set(1, Face().marker_vertices[11]);
  const ArkitMapper mapper(model, c);
  EXPECT_TRUE(mapper.has_eyelid_markers());
  const Eigen::VectorXd rest = Eigen::VectorXd::Zero(model.DofCount());
  const Eigen::Vector3d pu = model.rest().positions_mm[up].cast<double>();
  const Eigen::Vector3d lip = model.rest().positions_mm[Face().marker_vertices[11]].cast<double>();
  for (double drop_mm : {0.0, 2.0, 4.0, 6.0}) {  // 8 mm is a full blink
    const ArkitValues v = mapper.Map(rest, {pu - Eigen::Vector3d(0, drop_mm, 0), lip});
    EXPECT_NEAR(Channel(v, "eyeBlinkLeft"), drop_mm / 8.0, 1e-6) << drop_mm;
    EXPECT_EQ(Channel(v, "eyeWideLeft"), 0.0);
    EXPECT_EQ(Channel(v, "eyeBlinkRight"), 0.0);
  }
  ArkitValues v = mapper.Map(rest, {pu + Eigen::Vector3d(0, 1.5, 0), lip});  // raised 1.5 of 3 mm
  EXPECT_NEAR(Channel(v, "eyeWideLeft"), 0.5, 1e-6);
  EXPECT_EQ(Channel(v, "eyeBlinkLeft"), 0.0);
  v = mapper.Map(rest, {pu - Eigen::Vector3d(0, 20, 0), lip});  // clamped
  EXPECT_EQ(Channel(v, "eyeBlinkLeft"), 1.0);
  v = mapper.Map(rest, {Eigen::Vector3d::Constant(std::nan("")), lip});  // lid not seen: 0
  EXPECT_EQ(Channel(v, "eyeBlinkLeft"), 0.0);
  // A lower lid alone says nothing.
  Correspondences lower({"lower_lid_l", "lower_lip"});
  lower.Set(0, up);
  lower.Set(1, Face().marker_vertices[11]);
  EXPECT_FALSE(ArkitMapper(model, lower).has_eyelid_markers());
  ArkitMappingOptions bad;
  bad.lid_drop_full_mm = 0;
  EXPECT_THROW(ArkitMapper(model, c, bad), Error);
}

TEST(ArkitChannels, UntrackedMarkersAndBadInput) {
  const auto& model = *Face().model;
  const ArkitMapper mapper(model, DefaultCorrespondences());
  Eigen::VectorXd dofs = Eigen::VectorXd::Zero(model.DofCount());
  dofs[model.FindDof("orbicularis_oris")] = 0.4;
  // Every marker lost: the muscle half still works, the marker half is 0.
  const std::vector<Eigen::Vector3d> lost(Face().marker_names.size(), Eigen::Vector3d::Constant(std::nan("")));
  const ArkitValues v = mapper.Map(dofs, lost);
  EXPECT_NEAR(Channel(v, "mouthPucker"), 0.4, 1e-12);
  EXPECT_EQ(Channel(v, "mouthLeft"), 0.0);
  EXPECT_THROW(mapper.Map(Eigen::VectorXd::Zero(3), lost), Error);
  EXPECT_THROW(mapper.Map(dofs, std::vector<Eigen::Vector3d>(2)), Error);
  ArkitMappingOptions bad;
  bad.lateral_full_mm = 0;
  EXPECT_THROW(ArkitMapper(model, DefaultCorrespondences(), bad), Error);
  Correspondences outside(Face().marker_names);
  outside.Set(0, model.rest().VertexCount() + 5);
  EXPECT_THROW(ArkitMapper(model, outside), Error);
}

}  // namespace
}  // namespace facecap::perform
