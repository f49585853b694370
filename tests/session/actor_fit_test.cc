// Session::FitActorRig (issue 12): the loaded marker take as a range-of-motion take fits the face's
// rig; the fitted rig and the fit's record go into the setup file.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "facecap/perform/face_loading.h"
#include "facecap/session/session.h"
#include "rom_take_csv.h"

namespace facecap::session {
namespace {

namespace fs = std::filesystem;

TEST(SessionActorFit, FitsTheRigFromTheTakeAndSavesItInTheSetup) {
  const std::string dir = std::string(FACECAP_TEST_TMP) + "/session_actor_fit";
  fs::remove_all(dir);
  fs::create_directories(dir);
  const auto model = perform::LoadFaceModel();
  const int holds = testing::WriteRomTakeCsv(*model, dir + "/rom.csv", 3);
  Session s;
  ASSERT_TRUE(s.Wait(s.LoadMesh(DefaultFacePath())));
  // Refused, with the reason, before a take and a mapping exist; the face stays as it was.
  const JobHandle early = s.FitActorRig({});
  ASSERT_FALSE(s.Wait(early));
  EXPECT_NE(early.message().find("take"), std::string::npos) << early.message();
  ASSERT_TRUE(s.Wait(s.LoadTake(dir + "/rom.csv")));
  const JobHandle unmapped = s.FitActorRig({});
  ASSERT_FALSE(s.Wait(unmapped));
  EXPECT_NE(unmapped.message().find("mapping"), std::string::npos) << unmapped.message();
  ASSERT_TRUE(s.Wait(s.Suggest()));
  s.AcceptAllPairs();
  ASSERT_TRUE(s.FitRbf().converged);
  const auto before = s.face().model;
  const int revision = s.face().revision;

  const JobHandle fit = s.FitActorRig({});
  ASSERT_TRUE(s.Wait(fit)) << fit.message();
  EXPECT_NE(s.face().model, before);
  EXPECT_GT(s.face().revision, revision);
  EXPECT_TRUE(s.face().rig_edited);
  ASSERT_TRUE(s.face().actor_fit.is_object());
  EXPECT_EQ(s.face().actor_fit["holds"].size(), static_cast<size_t>(holds));
  EXPECT_LT(s.face().actor_fit["final_rms_mm"].get<double>(), s.face().actor_fit["initial_rms_mm"].get<double>());
  EXPECT_EQ(s.face().model->DofCount(), before->DofCount());

  ASSERT_TRUE(s.SaveSetup(dir + "/setup.json").ok);
  std::ifstream in(dir + "/setup.json");
  const nlohmann::json setup = nlohmann::json::parse(in);
  EXPECT_TRUE(setup["actor_fit"].is_object());
  EXPECT_EQ(setup["actor_fit"]["take"], dir + "/rom.csv");
  ASSERT_TRUE(setup["muscle_rig"].is_object());
  // The fitted rig is the one saved.
  const face::MuscleRig saved = face::MuscleRigFromJsonText(setup["muscle_rig"].dump(), "setup.json");
  ASSERT_EQ(saved.muscles.size(), s.face().model->rig().muscles.size());
  for (size_t k = 0; k < saved.muscles.size(); ++k)
    EXPECT_LT((saved.muscles[k].insertion_mm - s.face().model->rig().muscles[k].insertion_mm).norm(), 1e-3f);
}

}  // namespace
}  // namespace facecap::session
