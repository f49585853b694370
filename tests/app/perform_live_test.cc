// `facecap perform` live link and character outputs end to end (issue 13): a marker take of the
// default face performing with the head turning -> the compact glb (head on the node), the
// curves file with ARKit and head columns, the Live Link Face CSV, and the stream received by
// liblo's oscdump on the loopback (one bundle per frame, replayed at the take's rate), each value
// checked against the curves file; a character baked from the default face driven by its own
// ARKit-named shapes; bad stream URLs, an unknown host and a local port in use.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <random>
#include <sstream>

#include "../stream/oscdump.h"
#include "facecap/io/arkit_csv.h"
#include "facecap/io/character_glb.h"
#include "facecap/io/contraction_csv.h"
#include "facecap/io/gltf_export.h"
#include "facecap/io/marker_csv.h"
#include "facecap/perform/face_loading.h"
#include "facecap/perform/head_motion.h"
#include "facecap/tracking/marker_layout.h"
#include "performed_take.h"
#include "test_util.h"

namespace facecap {
namespace {

namespace fs = std::filesystem;

int RunFacecapLogged(const std::string& args, std::string* output, const std::string& log) {
  const int rc = std::system((std::string(FACECAP_EXE) + " " + args + " > " + log + " 2> " + log + ".err").c_str());
  std::ifstream in(log), err(log + ".err");
  std::stringstream o, e;
  o << in.rdbuf();
  e << err.rdbuf();
  *output = o.str() + e.str();
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

nlohmann::json Json(const std::string& out) {
  const size_t a = out.find('{'), b = out.rfind('}');
  return nlohmann::json::parse(out.substr(a, b - a + 1));
}

constexpr int kFrames = 36;
double YawAt(int f) { return 0.25 * std::sin(2.0 * M_PI * f / kFrames); }

// The default face smiling and opening its jaw while the head turns (yaw) in front of the camera.
std::string MakeTake(const face::FaceModel& model, const std::string& dir) {
  testing::PerformedTakeOptions options;
  options.head_turn_rad = 0.1;
  options.head_turn_axis = Eigen::Vector3d(1, 0.5, 0);
  options.head_shift_mm = Eigen::Vector3d(0, -50, -75);
  options.peak_dofs = {{"zygomatic_major_l", 0.8}, {"zygomatic_major_r", 0.7}};
  options.jaw_peak_rad = 0.15;
  options.noise_mm = 0.03;
  options.lost_frame = -1;
  options.reprojection_error_px = 0.2;
  Rigid3d head_from_mesh;
  head_from_mesh.R = Eigen::AngleAxisd(0.1, Eigen::Vector3d(1, 0.5, 0).normalized()).toRotationMatrix();
  head_from_mesh.t_mm = options.head_shift_mm;
  options.camera_from_head = [head_from_mesh](int f) {
    // world_from_mesh = Ry(yaw) + a drift: camera_from_head = W^-1 * that * mesh_from_head.
    Rigid3d world_from_mesh;
    world_from_mesh.R = perform::RotationFromYawPitchRoll(YawAt(f), 0, 0);
    world_from_mesh.t_mm = Eigen::Vector3d(0.5 * f, 0, -600);
    const Rigid3d c = perform::WorldFromCamera().Inverse() * world_from_mesh * head_from_mesh.Inverse();
    Eigen::Isometry3d camera_from_head = Eigen::Isometry3d::Identity();
    camera_from_head.linear() = c.R;
    camera_from_head.translation() = c.t_mm;
    return camera_from_head;
  };
  std::vector<std::vector<double>> truth;
  return testing::WritePerformedTake(model, dir, kFrames, &truth, options);
}

const face::FaceModel& Model() {
  static const auto m = perform::LoadFaceModel();
  return *m;
}

TEST(PerformLive, StreamsEveryFrameAsTheCurvesFileSaysAndExportsHeadPose) {
  if (!facecap::testing::HaveOscdump()) GTEST_SKIP() << "oscdump is not installed (Debian liblo-tools)";
  const std::string dir = facecap::testing::ScratchDir("perform_live");
  const std::string take = MakeTake(Model(), dir);
  const int port = facecap::testing::FreeUdpPort();
  facecap::testing::Oscdump dump(port, dir + "/facecap_dump.txt");
  ASSERT_TRUE(dump.running());
  std::string out;
  // Pure muscles (--corrective none), so that the curves alone say what the glb must play.
  ASSERT_EQ(RunFacecapLogged("perform --markers " + take + " --corrective none --out " + dir + "/face.glb --curves " +
                                 dir + "/curves.csv --arkit-csv " + dir + "/arkit.csv --stream osc://127.0.0.1:" +
                                 std::to_string(port) + " --stream-format facecap --realtime --json",
                             &out, dir + "/run.log"),
            0)
      << out;
  dump.Stop();
  const auto j = Json(out);
  std::printf("stream: %s\nglb: %s (%zu bytes)\n", j["stream"].dump().c_str(), j["glb"].dump().c_str(),
              j["bytes"].get<size_t>());
  EXPECT_EQ(j["stream"]["frames_sent"], kFrames);
  EXPECT_EQ(j["stream"]["send_errors"], 0);
  EXPECT_GE(j["stream"]["latency_ms"]["median"].get<double>(), 0.0);
  // Replayed at its own rate: 30 packets per second (not asserted tightly: a shared machine).
  EXPECT_GT(j["stream"]["packets_per_s"].get<double>(), 10.0);
  EXPECT_LT(j["stream"]["packets_per_s"].get<double>(), 60.0);

  const io::ContractionCurves curves = io::ReadContractionCsv(dir + "/curves.csv");
  ASSERT_EQ(curves.values.size(), static_cast<size_t>(kFrames));
  ASSERT_EQ(curves.extra_names, io::CurvesExtraColumns());
  // One bundle per frame: frame f's messages all follow its /facecap/frame, in order.
  const auto messages = dump.Messages();
  int frame = -1, frames_seen = 0;
  double worst = 0;
  for (const auto& m : messages) {
    if (m.path == "/facecap/frame") {
      frame = std::stoi(m.args[0]);
      ++frames_seen;
      EXPECT_NEAR(m.Float(1), curves.times_s[frame], 1e-6);
      continue;
    }
    ASSERT_GE(frame, 0) << m.path;
    const auto& dofs = curves.values[frame];
    const auto& extra = curves.extra_values[frame];
    if (m.path.rfind("/facecap/muscle/", 0) == 0) {
      const std::string name = m.path.substr(16);
      const auto it = std::find(curves.dof_names.begin(), curves.dof_names.end(), name);
      ASSERT_NE(it, curves.dof_names.end()) << name;
      worst = std::max(worst, std::abs(m.Float(0) - dofs[it - curves.dof_names.begin()]));
    } else if (m.path == "/facecap/jaw") {
      worst = std::max(worst, std::abs(m.Float(0) - dofs.back()));
    } else if (m.path.rfind("/facecap/blend/", 0) == 0) {
      const int c = io::FindExtraColumn(curves, "arkit_" + m.path.substr(15));
      ASSERT_GE(c, 0) << m.path;
      worst = std::max(worst, std::abs(m.Float(0) - extra[c]));
    } else if (m.path == "/facecap/head") {
      const char* cols[] = {"head_qx", "head_qy", "head_qz", "head_qw", "head_tx_mm", "head_ty_mm", "head_tz_mm"};
      for (int k = 0; k < 7; ++k)
        worst =
            std::max(worst, std::abs(m.Float(k) - extra[io::FindExtraColumn(curves, cols[k])]) / (k < 4 ? 1.0 : 100.0));
    }
  }
  EXPECT_EQ(frames_seen, kFrames) << dump.Text().substr(0, 2000);
  std::printf("streamed vs curves file: worst difference %.2e\n", worst);
  EXPECT_LT(worst, 1e-5);

  // The head pose everywhere: the curves file, the Live Link CSV and the glb's node.
  const io::ArkitTake arkit = io::ReadArkitCsv(dir + "/arkit.csv", 30);
  ASSERT_EQ(arkit.values.size(), static_cast<size_t>(kFrames));
  const io::GlbAnimation glb = io::ReadAnimatedGlb(dir + "/face.glb");
  double worst_yaw = 0, worst_glb = 0;
  for (int f = 0; f < kFrames; ++f) {
    worst_yaw =
        std::max(worst_yaw, std::abs(curves.extra_values[f][io::FindExtraColumn(curves, "head_yaw_rad")] - YawAt(f)));
    worst_yaw = std::max(worst_yaw, std::abs(arkit.head_yaw_pitch_roll_rad[f][0] - YawAt(f)));
    const Eigen::Quaternionf q(Eigen::AngleAxisf(static_cast<float>(YawAt(f)), Eigen::Vector3f::UnitY()));
    worst_yaw = std::max(worst_yaw, static_cast<double>(glb.NodeRotationAt(f / 30.0).angularDistance(q)));
    EXPECT_NEAR(glb.NodeTranslationAt(f / 30.0).x(), 0.5 * f, 0.5);
    // The compact glb plays facecap's own deformation of the curves within 0.05 mm.
    std::vector<Eigen::Vector3f> own;
    Model().DeformGeometric(curves.values[f], &own);
    const auto played = glb.PositionsAt(f / 30.0);
    for (size_t i = 0; i < own.size(); ++i) worst_glb = std::max(worst_glb, double((played[i] - own[i]).norm()));
    for (int c = 0; c < perform::kArkitChannelCount; ++c)
      EXPECT_NEAR(arkit.values[f][c], curves.extra_values[f][c], 1e-6);
  }
  std::printf("head yaw vs truth: worst %.4f rad; compact glb vs facecap: worst vertex %.4f mm\n", worst_yaw,
              worst_glb);
  EXPECT_LT(worst_yaw, 0.01);
  EXPECT_LE(worst_glb, 0.05);
  // The smile shows in the ARKit channels at the peak, the subject's left more than the right.
  const int peak = (kFrames + 4) / 2;
  EXPECT_GT(curves.extra_values[peak][io::FindExtraColumn(curves, "arkit_mouthSmileLeft")], 0.5);
  EXPECT_GT(curves.extra_values[peak][io::FindExtraColumn(curves, "arkit_jawOpen")], 0.3);
}

TEST(PerformLive, VmcCarriesTheArkitChannelsAndTheHeadInUnitysFrame) {
  if (!facecap::testing::HaveOscdump()) GTEST_SKIP() << "oscdump is not installed (Debian liblo-tools)";
  const std::string dir = facecap::testing::ScratchDir("perform_live_vmc");
  const std::string take = MakeTake(Model(), dir);
  const int port = facecap::testing::FreeUdpPort();
  facecap::testing::Oscdump dump(port, dir + "/vmc_dump.txt");
  std::string out;
  ASSERT_EQ(RunFacecapLogged("perform --markers " + take + " --out " + dir + "/face.glb --curves " + dir +
                                 "/curves.csv --stream osc://127.0.0.1:" + std::to_string(port) + " --json",
                             &out, dir + "/run.log"),
            0)
      << out;
  dump.Stop();
  const io::ContractionCurves curves = io::ReadContractionCsv(dir + "/curves.csv");
  int frame = -1, applies = 0;
  double worst = 0;
  for (const auto& m : dump.Messages()) {
    if (m.path == "/VMC/Ext/OK") ++frame;
    ASSERT_GE(frame, 0);
    const auto& extra = curves.extra_values.at(frame);
    if (m.path == "/VMC/Ext/Blend/Val") {
      worst = std::max(worst, std::abs(m.Float(1) - extra[io::FindExtraColumn(curves, "arkit_" + m.String(0))]));
    } else if (m.path == "/VMC/Ext/Bone/Pos") {
      EXPECT_EQ(m.String(0), "Head");
      // Unity: x mirrored, quaternion (x, -y, -z, w).
      worst = std::max(worst, std::abs(m.Float(4) - extra[io::FindExtraColumn(curves, "head_qx")]));
      worst = std::max(worst, std::abs(m.Float(5) + extra[io::FindExtraColumn(curves, "head_qy")]));
      worst = std::max(worst, std::abs(m.Float(7) - extra[io::FindExtraColumn(curves, "head_qw")]));
      worst = std::max(worst, std::abs(m.Float(1) + 0.001 * extra[io::FindExtraColumn(curves, "head_tx_mm")]));
    } else if (m.path == "/VMC/Ext/Blend/Apply") {
      ++applies;
    }
  }
  EXPECT_EQ(frame + 1, kFrames) << dump.Text().substr(0, 1000);
  EXPECT_EQ(applies, kFrames);
  EXPECT_LT(worst, 1e-5);
}

TEST(PerformLive, DrivesACharactersOwnArkitShapes) {
  const std::string dir = facecap::testing::ScratchDir("perform_character");
  const std::string take = MakeTake(Model(), dir);
  const perform::Character c = perform::BakeArkitCharacter(Model());
  io::CharacterAnimation still;
  still.times_s = {0.0};
  still.weights = {std::vector<double>(c.target_names.size(), 0.0)};
  io::ExportCharacterGlb(c, still, dir + "/character.glb");
  std::string out;
  ASSERT_EQ(RunFacecapLogged("perform --markers " + take + " --mesh " + dir + "/character.glb --out " + dir +
                                 "/driven.glb --curves " + dir + "/curves.csv --json",
                             &out, dir + "/run.log"),
            0)
      << out;
  const auto j = Json(out);
  std::printf("character: %s, %zu bytes for %d frames\n", j["character"].dump().c_str(), j["bytes"].get<size_t>(),
              kFrames);
  EXPECT_EQ(j["character"]["targets"], c.target_names.size());
  EXPECT_EQ(j["character"]["arkit_named"], c.target_names.size());
  // Measured 0.54 mm with the 37-muscle default rig (0.4 with the paper's 17).
  EXPECT_LT(j["character"]["marker_rms_mm"]["median"].get<double>(), 0.6);
  const perform::Character driven = io::LoadCharacterGlb(dir + "/driven.glb");
  EXPECT_EQ(driven.target_names, c.target_names);
  const io::GlbAnimation g = io::ReadAnimatedGlb(dir + "/driven.glb");
  ASSERT_EQ(g.key_times_s.size(), static_cast<size_t>(kFrames));
  const size_t nk = c.target_names.size();
  const int peak = (kFrames + 4) / 2;
  const auto index = [&](const char* n) {
    return std::find(c.target_names.begin(), c.target_names.end(), n) - c.target_names.begin();
  };
  std::printf("peak weights: smileL %.3f smileR %.3f jawOpen %.3f\n",
              g.key_weights[peak * nk + index("mouthSmileLeft")], g.key_weights[peak * nk + index("mouthSmileRight")],
              g.key_weights[peak * nk + index("jawOpen")]);
  // The baked shapes overlap (cheekSquint and mouthDimple carry the smile muscle too), so the smile
  // may be shared between them; the face they make is the truth, and the jaw is its own shape.
  EXPECT_GT(g.key_weights[peak * nk + index("mouthSmileLeft")], 0.3);
  EXPECT_GT(g.key_weights[peak * nk + index("mouthSmileRight")], 0.3);
  EXPECT_NEAR(g.key_weights[peak * nk + index("jawOpen")], 0.15 / Model().DofMax(Model().JawDof()), 0.1);
  EXPECT_LT(g.key_weights[0 * nk + index("mouthSmileLeft")], 0.1);
  std::vector<double> truth = Model().RestDofs();
  truth[Model().FindDof("zygomatic_major_l")] = 0.8;
  truth[Model().FindDof("zygomatic_major_r")] = 0.7;
  truth[Model().JawDof()] = 0.15;
  std::vector<Eigen::Vector3f> want;
  Model().DeformGeometric(truth, &want);
  const auto played = g.PositionsAt(peak / 30.0);
  double sum = 0;
  for (size_t i = 0; i < want.size(); ++i) sum += (played[i] - want[i]).squaredNorm();
  std::printf("driven character vs the true face at the peak: RMS %.3f mm\n", std::sqrt(sum / want.size()));
  EXPECT_LT(std::sqrt(sum / want.size()), 1.0);
  // A character glb without morph targets is refused with a message.
  io::MeshAnimation bare;
  bare.rest_positions_mm = c.neutral.positions_mm;
  bare.triangles = c.neutral.triangles;
  bare.times_s = {0.0};
  bare.frames_mm = {bare.rest_positions_mm};
  io::ExportCompactGlb(bare, dir + "/bare.glb");
  EXPECT_NE(RunFacecapLogged("perform --markers " + take + " --mesh " + dir + "/bare.glb --out " + dir + "/x.glb", &out,
                             dir + "/bad.log"),
            0);
  EXPECT_NE(out.find("no morph targets"), std::string::npos) << out;
  EXPECT_FALSE(fs::exists(dir + "/x.glb"));
}

// --save-setup with a character records it as the character (not as a mesh) and --setup drives it again.
TEST(PerformLive, ASetupSavedWithACharacterReloadsTheCharacter) {
  const std::string dir = facecap::testing::ScratchDir("perform_character_setup");
  const std::string take = MakeTake(Model(), dir);
  const perform::Character c = perform::BakeArkitCharacter(Model());
  io::CharacterAnimation still;
  still.times_s = {0.0};
  still.weights = {std::vector<double>(c.target_names.size(), 0.0)};
  io::ExportCharacterGlb(c, still, dir + "/character.glb");
  std::string out;
  ASSERT_EQ(RunFacecapLogged("perform --markers " + take + " --mesh " + dir + "/character.glb --out " + dir +
                                 "/first.glb --save-setup " + dir + "/setup.json --json",
                             &out, dir + "/first.log"),
            0)
      << out;
  const auto first = Json(out);
  std::ifstream in(dir + "/setup.json");
  const nlohmann::json setup = nlohmann::json::parse(in);
  EXPECT_EQ(setup["mesh_path"], "");
  ASSERT_TRUE(setup["character"].is_object()) << setup.dump();
  EXPECT_EQ(fs::path(setup["character"]["path"].get<std::string>()).filename(), "character.glb");
  EXPECT_TRUE(setup["character"]["shapes"].empty());
  ASSERT_EQ(RunFacecapLogged(
                "perform --markers " + take + " --setup " + dir + "/setup.json --out " + dir + "/again.glb --json",
                &out, dir + "/again.log"),
            0)
      << out;
  const auto again = Json(out);
  ASSERT_TRUE(again.contains("character")) << out;
  EXPECT_EQ(again["character"]["targets"], c.target_names.size());
  EXPECT_EQ(io::LoadCharacterGlb(dir + "/again.glb").target_names, c.target_names);
  // The same pairs and RBF: the same weights, frame by frame.
  const io::GlbAnimation a = io::ReadAnimatedGlb(dir + "/first.glb");
  const io::GlbAnimation b = io::ReadAnimatedGlb(dir + "/again.glb");
  ASSERT_EQ(a.key_weights.size(), b.key_weights.size());
  double worst = 0;
  for (size_t i = 0; i < a.key_weights.size(); ++i)
    worst = std::max(worst, static_cast<double>(std::abs(a.key_weights[i] - b.key_weights[i])));
  EXPECT_LT(worst, 1e-4);
  EXPECT_NEAR(first["character"]["marker_rms_mm"]["median"].get<double>(),
              again["character"]["marker_rms_mm"]["median"].get<double>(), 1e-3);
  // A setup whose character is missing says so.
  nlohmann::json broken = setup;
  broken["character"]["path"] = dir + "/nowhere.glb";
  std::ofstream(dir + "/broken.json") << broken.dump();
  EXPECT_NE(RunFacecapLogged("perform --markers " + take + " --setup " + dir + "/broken.json --out " + dir + "/x.glb",
                             &out, dir + "/broken.log"),
            0);
  EXPECT_NE(out.find("nowhere.glb"), std::string::npos) << out;
}

TEST(PerformLive, DrivesIctFaceKitsArkitNamedExpressions) {
  const fs::path ict = fs::path(FACECAP_SHARED_DIR) / "meshes";
  if (!fs::exists(ict / "ict_neutral.obj") || !fs::exists(ict / "ict_expressions"))
    GTEST_SKIP() << "ICT-FaceKit meshes are not in " << ict;
  const std::string dir = facecap::testing::ScratchDir("perform_ict");
  const std::string take = MakeTake(Model(), dir);
  std::string out;
  ASSERT_EQ(
      RunFacecapLogged("perform --markers " + take + " --mesh " + (ict / "ict_neutral.obj").string() + " --shapes " +
                           (ict / "ict_expressions").string() + " --out " + dir + "/ict.glb --json",
                       &out, dir + "/run.log"),
      0)
      << out;
  const auto j = Json(out);
  std::printf("ICT character: %s\n", j["character"].dump().c_str());
  EXPECT_EQ(j["character"]["arkit_named"], j["character"]["targets"]);
  const perform::Character driven = io::LoadCharacterGlb(dir + "/ict.glb");
  const io::GlbAnimation g = io::ReadAnimatedGlb(dir + "/ict.glb");
  const size_t nk = driven.target_names.size();
  ASSERT_EQ(g.key_weights.size(), nk * kFrames);
  const auto weight = [&](int f, const char* n) {
    const auto it = std::find(driven.target_names.begin(), driven.target_names.end(), n);
    return it == driven.target_names.end() ? -1.0 : g.key_weights[f * nk + (it - driven.target_names.begin())];
  };
  const int peak = (kFrames + 4) / 2;
  std::printf("ICT peak: jawOpen %.3f mouthSmile_L %.3f mouthSmile_R %.3f\n", weight(peak, "jawOpen"),
              weight(peak, "mouthSmile_L"), weight(peak, "mouthSmile_R"));
  EXPECT_GT(weight(peak, "jawOpen"), 0.3);
  EXPECT_GT(weight(peak, "mouthSmile_L"), 0.15);
  EXPECT_GT(weight(peak, "mouthSmile_R"), 0.15);
  for (size_t k = 0; k < nk; ++k) EXPECT_LT(g.key_weights[k], 0.1) << driven.target_names[k] << " at the neutral start";
}

TEST(PerformLive, BadStreamTargetsFailClearlyAndLeaveTheOtherOutputs) {
  const std::string dir = facecap::testing::ScratchDir("perform_live_bad");
  const std::string take = MakeTake(Model(), dir);
  std::string out;
  for (const char* url : {"127.0.0.1:9000", "osc://127.0.0.1", "osc://127.0.0.1:99999", "osc://:9000"}) {
    EXPECT_NE(RunFacecapLogged("perform --markers " + take + " --out " + dir + "/malformed.glb --stream " + url, &out,
                               dir + "/run.log"),
              0);
    EXPECT_NE(out.find("--stream"), std::string::npos) << out;
    EXPECT_FALSE(fs::exists(dir + "/malformed.glb"));  // stopped before anything was written
  }
  EXPECT_NE(RunFacecapLogged("perform --markers " + take + " --out " + dir +
                                 "/x.glb --stream osc://127.0.0.1:9000 --stream-format osc2",
                             &out, dir + "/run.log"),
            0);
  EXPECT_NE(out.find("--stream-format"), std::string::npos) << out;
  // A host that does not resolve: the message says so, and the glb and curves are still written.
  EXPECT_EQ(RunFacecapLogged("perform --markers " + take + " --out " + dir + "/unknown.glb --curves " + dir +
                                 "/unknown.csv --stream osc://no-such-host.invalid:39539",
                             &out, dir + "/run.log"),
            1);
  EXPECT_NE(out.find("no-such-host.invalid"), std::string::npos) << out;
  EXPECT_TRUE(fs::exists(dir + "/unknown.glb"));
  EXPECT_EQ(io::ReadContractionCsv(dir + "/unknown.csv").values.size(), static_cast<size_t>(kFrames));
  // A local port in use.
  const int fd = socket(AF_INET, SOCK_DGRAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_ANY);
  const int held = facecap::testing::FreeUdpPort();
  a.sin_port = htons(held);
  ASSERT_EQ(bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof(a)), 0);
  EXPECT_EQ(RunFacecapLogged("perform --markers " + take + " --out " + dir +
                                 "/inuse.glb --stream osc://127.0.0.1:39539?from=" + std::to_string(held),
                             &out, dir + "/run.log"),
            1);
  close(fd);
  EXPECT_NE(out.find("in use"), std::string::npos) << out;
  EXPECT_TRUE(fs::exists(dir + "/inuse.glb"));
}

}  // namespace
}  // namespace facecap
