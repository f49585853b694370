// `facecap fit-rig --take`: the per-actor rig fit from a tracked range-of-motion take (issue 12),
// saved into the setup file that `facecap perform --setup` reads.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "app/app_test_util.h"
#include "facecap/perform/face_loading.h"
#include "facecap/perform/setup_file.h"
#include "rom_take_csv.h"

namespace facecap {
namespace {

namespace fs = std::filesystem;
using testing::RunFacecap;

TEST(FitRigCommand, FromATrackedTakeIntoTheSetup) {
  const std::string dir = std::string(FACECAP_TEST_TMP) + "/fit_rig_command";
  fs::remove_all(dir);
  fs::create_directories(dir);
  const int holds = testing::WriteRomTakeCsv(*perform::LoadFaceModel(), dir + "/rom.csv", 2);
  const std::string log = dir + "/log.txt";
  auto r = RunFacecap(
      "fit-rig --take " + dir + "/rom.csv --save-setup " + dir + "/setup.json --out " + dir + "/rig.json", log);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("hold hold_" + std::to_string(holds)), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("to " + std::to_string(holds) + " held expressions, 12 markers"), std::string::npos)
      << r.output;
  const perform::SetupFile setup = perform::LoadSetup(dir + "/setup.json");  // perform --setup reads it
  ASSERT_TRUE(setup.actor_fit.is_object());
  EXPECT_EQ(setup.actor_fit["holds"].size(), static_cast<size_t>(holds));
  EXPECT_LT(setup.actor_fit["final_rms_mm"].get<double>(), setup.actor_fit["initial_rms_mm"].get<double>());
  EXPECT_TRUE(setup.muscle_rig.is_object());
  EXPECT_EQ(setup.correspondences.AssignedCount(), 12);
  EXPECT_TRUE(setup.rbf.has_value());
  EXPECT_TRUE(fs::exists(dir + "/rig.json"));

  // Given ranges: one hold, the neutral's frames; a second fit from that setup starts from the
  // mesh's own rig again (the setup's rig is a fitted one).
  r = RunFacecap("fit-rig --take " + dir + "/rom.csv --setup " + dir +
                     "/setup.json --neutral-frames 0-9 --holds "
                     "smile:18-33 --save-setup " +
                     dir + "/setup2.json",
                 log);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("hold smile:18-33"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("to 1 held expressions"), std::string::npos) << r.output;
  EXPECT_EQ(perform::LoadSetup(dir + "/setup2.json").actor_fit["neutral"], "0-9");

  // Bad input names what is wrong and writes nothing.
  r = RunFacecap("fit-rig --take " + dir + "/rom.csv --holds 50-40 --out " + dir + "/bad.json", log);
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.output.find("--holds"), std::string::npos) << r.output;
  r = RunFacecap("fit-rig --take " + dir + "/rom.csv --holds 5000-5010 --out " + dir + "/bad.json", log);
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.output.find("no frame"), std::string::npos) << r.output;
  r = RunFacecap("fit-rig --take " + dir + "/rom.csv --neutral x.obj --out " + dir + "/bad.json", log);
  EXPECT_NE(r.exit_code, 0);
  r = RunFacecap("fit-rig --take " + dir + "/no_such.csv --out " + dir + "/bad.json", log);
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.output.find("no_such.csv"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(dir + "/bad.json"));
}

}  // namespace
}  // namespace facecap
