// The Export step: a performed synthetic take exported (curves CSV, animated .glb, markers C3D),
// files read back; a missing folder gives a message and no crash.
#include <gtest/gtest.h>

#include <filesystem>

#include "app_test_util.h"
#include "facecap/io/contraction_csv.h"
#include "facecap/io/gltf_export.h"
#include "test_util.h"

namespace facecap {
namespace {

using testing::NoStudio;
using testing::RunFacecap;
using testing::ScratchDir;

TEST(ExportStep, WritesCurvesGlbAndMarkers) {
  const std::string dir = ScratchDir("export_step");
  const auto run = RunFacecap(
      "--screenshot " + dir + "/export.png --size 1200x800 --step Export --markers synth --export " + dir + "/out",
      dir + "/log.txt", true);
  if (NoStudio(run)) GTEST_SKIP();
  ASSERT_EQ(run.exit_code, 0) << run.output;
  // The folder does not exist yet: the exports say so and write nothing.
  EXPECT_NE(run.output.find("the folder does not exist"), std::string::npos) << run.output;
  EXPECT_FALSE(std::filesystem::exists(dir + "/out/performance.glb"));

  std::filesystem::create_directories(dir + "/out");
  const auto again = RunFacecap(
      "--screenshot " + dir + "/export.png --size 1200x800 --step Export --markers synth --export " + dir + "/out",
      dir + "/log2.txt", true);
  ASSERT_EQ(again.exit_code, 0) << again.output;
  const io::ContractionCurves curves = io::ReadContractionCsv(dir + "/out/performance_curves.csv");
  EXPECT_EQ(curves.times_s.size(), 128u);
  EXPECT_EQ(curves.dof_names.size(), 44u);  // the default rig: 43 muscles and the jaw
  const io::GlbAnimation glb = io::ReadAnimatedGlb(dir + "/out/performance.glb");
  // The compact deformation basis by default: a key per frame, far fewer targets than frames.
  EXPECT_EQ(glb.key_times_s.size(), 128u);
  EXPECT_GT(glb.target_offsets_mm.size(), 0u);
  EXPECT_LT(glb.target_offsets_mm.size(), 128u);
  EXPECT_GT(std::filesystem::file_size(dir + "/out/performance_markers.c3d"), 512u);
}

}  // namespace
}  // namespace facecap
