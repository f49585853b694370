// `facecap perform` end to end: a marker CSV made from the default face performing known
// contractions (in a head frame turned and shifted from the mesh frame) -> glTF + curves; the
// exported face matches the truth, and the glTF matches facecap's own deformation of the exported
// curves within 0.1 mm.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <random>
#include <sstream>

#include "facecap/io/contraction_csv.h"
#include "facecap/io/gltf_export.h"
#include "facecap/io/marker_csv.h"
#include "facecap/perform/face_ik_model.h"
#include "facecap/perform/face_loading.h"
#include "facecap/tracking/marker_layout.h"
#include "performed_take.h"

namespace facecap {
namespace {

namespace fs = std::filesystem;

int RunFacecap(const std::string& args, std::string* output) {
  const std::string log = std::string(FACECAP_TEST_TMP) + "/perform_command.log";
  const int rc = std::system((std::string(FACECAP_EXE) + " " + args + " > " + log + " 2>" + log + ".err").c_str());
  std::ifstream in(log), err(log + ".err");
  std::stringstream out_text, err_text;  // read apart: inserting an empty buffer sets failbit
  out_text << in.rdbuf();
  err_text << err.rdbuf();
  *output = out_text.str() + err_text.str();
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

struct Take {
  std::string csv;
  std::vector<std::vector<double>> true_dofs;
};

// The tracker's CSV for `frames` frames of the default face (first 5 frames neutral): a smile, the
// inner brows and the jaw, with 0.05 mm of noise.
Take MakeTake(const face::FaceModel& model, const std::string& dir, int frames) {
  testing::PerformedTakeOptions options;
  options.neutral_frames = 5;
  options.head_turn_rad = 0.1;
  options.head_turn_axis = Eigen::Vector3d(1, 0.5, 0);
  options.head_shift_mm = Eigen::Vector3d(0, -50, -75);
  options.peak_dofs = {
      {"zygomatic_major_l", 0.8}, {"zygomatic_major_r", 0.7}, {"frontalis_inner_l", 0.5}, {"frontalis_inner_r", 0.5}};
  options.jaw_peak_rad = 0.12;
  options.noise_mm = 0.05;
  options.lost_frame = 12;
  options.lost_marker = 6;
  options.reprojection_error_px = 0.2;
  Take take;
  take.csv = testing::WritePerformedTake(model, dir, frames, &take.true_dofs, options);
  return take;
}

TEST(PerformCommand, MarkersToGltfAndCurvesMatchTheTruth) {
  const std::string dir = std::string(FACECAP_TEST_TMP) + "/perform_command";
  fs::remove_all(dir);
  fs::create_directories(dir);
  const auto model = perform::LoadFaceModel();
  const Take take = MakeTake(*model, dir, 20);
  std::string out;
  // Pure muscles (--corrective none), so the curves alone reproduce the exported mesh exactly.
  ASSERT_EQ(RunFacecap("perform --markers " + take.csv + " --out " + dir + "/anim.glb --curves " + dir +
                           "/curves.csv --save-setup " + dir + "/setup.json --corrective none --json",
                       &out),
            0)
      << out;
  const auto j = nlohmann::json::parse(out.substr(0, out.rfind('}') + 1));
  EXPECT_EQ(j["frames"], 20);
  EXPECT_EQ(j["markers_paired"], 12);
  EXPECT_LE(j["ik_residual_mm"]["max"].get<double>(), 0.5);

  const io::GlbAnimation glb = io::ReadAnimatedGlb(dir + "/anim.glb");
  const io::ContractionCurves curves = io::ReadContractionCsv(dir + "/curves.csv");
  ASSERT_EQ(curves.values.size(), 20u);
  EXPECT_EQ(curves.dof_names.back(), "jaw");
  double worst_truth = 0, worst_export = 0;
  for (int f : {0, 7, 12, 14, 19}) {
    std::vector<Eigen::Vector3f> truth, own;
    model->DeformGeometric(take.true_dofs[f], &truth);
    model->DeformGeometric(curves.values[f], &own);
    const auto played = glb.PositionsAt(f / 30.0);
    double sum = 0, max_export = 0;
    for (size_t i = 0; i < truth.size(); ++i) {
      sum += (played[i] - truth[i]).squaredNorm();
      max_export = std::max(max_export, static_cast<double>((played[i] - own[i]).norm()));
    }
    worst_truth = std::max(worst_truth, std::sqrt(sum / truth.size()));
    worst_export = std::max(worst_export, max_export);
  }
  std::printf("vertex RMS vs truth %.3f mm; glTF vs own deformation max %.4f mm\n", worst_truth, worst_export);
  EXPECT_LE(worst_truth, 1.0);
  EXPECT_LE(worst_export, 0.1);

  // The saved setup reproduces the run; the JT solver runs too.
  ASSERT_EQ(RunFacecap("perform --markers " + take.csv + " --setup " + dir + "/setup.json --solver jt --out " + dir +
                           "/anim_jt.glb --json",
                       &out),
            0)
      << out;
  const auto jt = nlohmann::json::parse(out.substr(0, out.rfind('}') + 1));
  EXPECT_EQ(jt["solver"], "jt");
  EXPECT_EQ(jt["correspondences"], "setup");
}

TEST(PerformCommand, BadArgumentsFailWithAMessage) {
  const std::string dir = std::string(FACECAP_TEST_TMP) + "/perform_command_bad";
  fs::create_directories(dir);
  std::string out;
  EXPECT_NE(RunFacecap("perform --out " + dir + "/x.glb", &out), 0);
  EXPECT_NE(out.find("--markers"), std::string::npos) << out;
  EXPECT_NE(RunFacecap("perform --markers " + dir + "/missing.csv --out " + dir + "/x.glb", &out), 0);
  EXPECT_NE(out.find("missing.csv"), std::string::npos) << out;
  std::ofstream(dir + "/m.csv") << "frame,time_s,marker,x_mm,y_mm,z_mm,status\n";
  EXPECT_NE(RunFacecap("perform --markers " + dir + "/m.csv --solver newton --out " + dir + "/x.glb", &out), 0);
  EXPECT_NE(out.find("--solver"), std::string::npos) << out;
}

}  // namespace
}  // namespace facecap
