// Session::FitActorRig (issue 12): the loaded marker take as a range-of-motion take fits the face's
// rig; the fitted rig and the fit's record go into the setup file; the Perform view's control and
// the start-up script drive the same operation.
#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <thread>

#include "facecap/perform/face_loading.h"
#include "facecap/perform/rom_take.h"
#include "facecap/session/session.h"
#include "facecap/session/startup_script.h"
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

// What the Perform view's Actor fit does: the job on the face part (whoever started it), typed
// neutral frames (the RBF fitted again), typed holds, a cancel that leaves the face as it was, and
// the start-up script's --fit-actor.
TEST(SessionActorFit, TheViewsFitIsAJobOnTheFaceWithItsResultAndItsNeutral) {
  const std::string dir = std::string(FACECAP_TEST_TMP) + "/session_actor_fit_view";
  fs::remove_all(dir);
  fs::create_directories(dir);
  const auto model = perform::LoadFaceModel();
  testing::WriteRomTakeCsv(*model, dir + "/rom.csv", 2);
  Session s;
  ASSERT_TRUE(s.Wait(s.LoadMesh(DefaultFacePath())));
  EXPECT_FALSE(s.face().actor_fit_job.valid());
  // No take: the neutral frames are refused, with the reason.
  EXPECT_FALSE(s.UseNeutralFrames({"", 0, 9}).ok);
  ASSERT_TRUE(s.Wait(s.LoadTake(dir + "/rom.csv")));
  ASSERT_TRUE(s.Wait(s.Suggest()));
  s.AcceptAllPairs();
  ASSERT_TRUE(s.FitRbf().converged);
  const std::vector<Eigen::Vector3d> neutral = s.mapping().neutral_in_head_mm;
  // A range outside the take: refused, the neutral and the RBF stay.
  const Status outside = s.UseNeutralFrames({"", 5000, 5010});
  EXPECT_FALSE(outside.ok);
  EXPECT_NE(outside.message.find("no frame"), std::string::npos) << outside.message;
  EXPECT_TRUE(s.mapping().rbf.has_value());
  // The neutral's frames: their mean, the RBF dropped until fitted again.
  ASSERT_TRUE(s.UseNeutralFrames({"hold_1", 0, 9}).ok);
  EXPECT_EQ(s.mapping().neutral_frames, "0-9");
  EXPECT_FALSE(s.mapping().rbf.has_value());
  double moved_mm = 0;
  for (size_t i = 0; i < neutral.size(); ++i)
    moved_mm = std::max(moved_mm, (s.mapping().neutral_in_head_mm[i] - neutral[i]).norm());
  EXPECT_LT(moved_mm, 0.5);  // the take's neutral is these frames' mean (up to the noise)
  ASSERT_TRUE(s.FitRbf().converged);

  // Cancelled: the handle says so, the face is as it was.
  const auto before = s.face().model;
  const int revision = s.face().revision;
  const JobHandle cancelled = s.FitActorRig({});
  EXPECT_TRUE(s.face().actor_fit_job.SameJob(cancelled));
  EXPECT_TRUE(cancelled.running());
  cancelled.Cancel();
  EXPECT_FALSE(s.Wait(cancelled));
  EXPECT_TRUE(cancelled.cancelled());
  EXPECT_EQ(s.face().model, before);
  EXPECT_EQ(s.face().revision, revision);
  EXPECT_EQ(s.face().actor_fit_result, nullptr);

  // Typed holds: one hold, fitted; the typed result and the record agree and name the neutral.
  perform::RomDescription rom;
  rom.holds = perform::ParseFrameRanges("smile:18-33", "holds");
  const JobHandle fit = s.FitActorRig(rom);
  ASSERT_TRUE(s.Wait(fit)) << fit.message();
  ASSERT_NE(s.face().actor_fit_result, nullptr);
  const perform::RomFit& result = *s.face().actor_fit_result;
  ASSERT_EQ(result.holds.size(), 1u);
  EXPECT_EQ(result.holds[0].ToString(), "smile:18-33");
  EXPECT_LT(result.summary.final_rms_mm, result.summary.initial_rms_mm);
  EXPECT_EQ(s.face().actor_fit["neutral"], "0-9");
  EXPECT_DOUBLE_EQ(s.face().actor_fit["final_rms_mm"].get<double>(), result.summary.final_rms_mm);
  EXPECT_EQ(s.face().model, s.face().actor_fit_model);

  // A bad hold: the handle fails with the reason; the fitted face stays.
  perform::RomDescription bad;
  bad.holds = {{"late", 5000, 5010}};
  const auto fitted = s.face().model;
  const JobHandle failed = s.FitActorRig(bad);
  ASSERT_FALSE(s.Wait(failed));
  EXPECT_TRUE(s.face().actor_fit_job.failed());
  EXPECT_NE(failed.message().find("no frame"), std::string::npos) << failed.message();
  EXPECT_EQ(s.face().model, fitted);
}

TEST(SessionActorFit, TheStartupScriptFitsTheTakeOnceMapped) {
  const std::string dir = std::string(FACECAP_TEST_TMP) + "/session_actor_fit_script";
  fs::remove_all(dir);
  fs::create_directories(dir);
  const int holds = testing::WriteRomTakeCsv(*perform::LoadFaceModel(), dir + "/rom.csv", 2);
  StartupOptions options;
  options.markers = dir + "/rom.csv";
  options.fit_actor = true;
  StartupScript script = MakeStartupScript(options);
  Session s;
  for (int i = 0; i < 20000 && !script.Done(); ++i) {
    s.Poll();
    script.Poll(s);
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  ASSERT_TRUE(script.Done());
  ASSERT_FALSE(script.Failed()) << ::testing::PrintToString(script.Report());
  ASSERT_TRUE(s.face().actor_fit_job.ok());
  ASSERT_NE(s.face().actor_fit_result, nullptr);
  EXPECT_EQ(s.face().actor_fit_result->holds.size(), static_cast<size_t>(holds));
}

}  // namespace
}  // namespace facecap::session
