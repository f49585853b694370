// The Session with no display: the project's parts change only through its operations, each
// operation reports how it ended, and the whole path (mesh -> take -> map -> perform -> export)
// gives the numbers the studio shows. Known truth: the synthetic take is the default face
// performing the six expressions with 0.05 mm noise, so the IK must reproduce it closely.
#include "facecap/session/session.h"

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <random>
#include <thread>

#include "facecap/calib/synthetic_views.h"
#include "facecap/core/error.h"
#include "facecap/io/contraction_csv.h"
#include "test_util.h"

namespace facecap::session {
namespace {

// The default rig: 37 muscles (the paper's 17 and the 20 real expressions need, docs/face.md) and the jaw.
constexpr int kDefaultRigDofs = 44;  // the default rig: 43 muscles + the jaw (issue 12 session 6)

namespace fs = std::filesystem;

bool LogHas(Session& s, const std::string& text) {
  for (const LogEntry& e : s.log().Snapshot())
    if (e.text.find(text) != std::string::npos) return true;
  return false;
}

// The default face with its rig, the synthetic take, suggested + accepted pairs and a fitted RBF.
void MapSyntheticTake(Session& s) {
  ASSERT_TRUE(s.Wait(s.LoadMesh(DefaultFacePath())));
  ASSERT_TRUE(s.Wait(s.LoadTake("synth")));
  ASSERT_TRUE(s.Wait(s.Suggest()));
  s.AcceptAllPairs();
  ASSERT_TRUE(s.FitRbf().converged);
  ASSERT_TRUE(s.mapping().Ready());
}

TEST(Session, LoadMeshBuildsTheDefaultFacesRigAndRestPose) {
  Session s;
  EXPECT_EQ(s.face().revision, 0);
  const JobHandle h = s.LoadMesh(DefaultFacePath());
  EXPECT_TRUE(h.running());
  ASSERT_TRUE(s.Wait(h)) << h.message();
  EXPECT_EQ(s.face().revision, 1);
  EXPECT_GT(s.face().rest.VertexCount(), 1000);
  ASSERT_NE(s.face().model, nullptr);
  EXPECT_EQ(s.face().model->DofCount(), kDefaultRigDofs);
  EXPECT_EQ(s.face().expressions.size(), 6u);
  EXPECT_FALSE(s.face().rig_edited);
  EXPECT_EQ(s.pose().dofs, s.face().model->RestDofs());
  EXPECT_TRUE(LogHas(s, "43 muscles and a jaw"));
  EXPECT_TRUE(IsDefaultFace(s.face().mesh_path));
  EXPECT_EQ(fs::path(RigPathForMesh(s.face().mesh_path)).filename(), "default_rig.json");
}

TEST(Session, AMissingMeshFailsWithItsNameAndKeepsTheFaceLoaded) {
  Session s;
  ASSERT_TRUE(s.Wait(s.LoadMesh(DefaultFacePath())));
  const int revision = s.face().revision;
  const std::string missing = testing::ScratchDir("session_missing_mesh") + "/nope.obj";
  const JobHandle h = s.LoadMesh(missing);
  EXPECT_FALSE(s.Wait(h));
  EXPECT_TRUE(h.failed());
  EXPECT_NE(h.message().find("nope.obj"), std::string::npos) << h.message();
  EXPECT_EQ(s.face().revision, revision);
  EXPECT_NE(s.face().model, nullptr);
  EXPECT_FALSE(s.log().TakePendingError().empty());
}

TEST(Session, AMeshWithoutARigGetsTheDefaultRigCarriedOntoIt) {
  Session s;
  // The default face scaled and saved elsewhere: no rig file beside it.
  const std::string dir = testing::ScratchDir("session_transfer");
  fs::copy_file(DefaultFacePath(), dir + "/other_face.obj");
  ASSERT_TRUE(s.Wait(s.LoadMesh(dir + "/other_face.obj")));
  EXPECT_EQ(s.face().model, nullptr);
  EXPECT_FALSE(IsDefaultFace(s.face().mesh_path));
  EXPECT_EQ(RigPathForMesh(s.face().mesh_path), dir + "/other_face_rig.json");
  const JobHandle h = s.TransferRig();
  ASSERT_TRUE(s.Wait(h)) << h.message();
  ASSERT_NE(s.face().model, nullptr);
  EXPECT_EQ(s.face().model->DofCount(), kDefaultRigDofs);
  EXPECT_TRUE(s.face().rig_edited);
  EXPECT_TRUE(s.SaveRig().ok);
  EXPECT_TRUE(fs::exists(dir + "/other_face_rig.json"));
  EXPECT_FALSE(s.face().rig_edited);
}

TEST(Session, OperationsRefusedForMissingInputSayWhatIsMissing) {
  Session s;
  const JobHandle take = s.LoadTake("synth");  // no rig yet
  EXPECT_TRUE(take.failed());
  EXPECT_NE(take.message().find("muscle rig"), std::string::npos);
  EXPECT_TRUE(s.Suggest().failed());
  EXPECT_TRUE(s.ProcessTake().failed());
  EXPECT_TRUE(s.TransferRig().failed());
  const JobHandle exported = s.Export(ExportKind::kCurves, {});
  EXPECT_TRUE(exported.failed());
  EXPECT_NE(exported.message().find("nothing recorded"), std::string::npos);
  const Status run = s.StartRun({});
  EXPECT_FALSE(run.ok);
  EXPECT_FALSE(s.run().Active());
  EXPECT_FALSE(s.FitRbf().converged);
  EXPECT_FALSE(s.mapping().rbf.has_value());
  EXPECT_FALSE(s.ShowExpression("joy", 0.8));
  const JobHandle setup = s.LoadSetup(testing::ScratchDir("session_no_setup") + "/none.json");
  EXPECT_TRUE(setup.failed());
  EXPECT_TRUE(s.Wait(s.LoadTake(testing::ScratchDir("session_no_take") + "/none.csv")) == false);
  EXPECT_TRUE(s.mapping().names.empty());
}

TEST(Session, TheSyntheticTakeIsSuggestedAcceptedAndFitted) {
  Session s;
  ASSERT_TRUE(s.Wait(s.LoadMesh(DefaultFacePath())));
  const int before = s.mapping().revision;
  ASSERT_TRUE(s.Wait(s.LoadTake("synth")));
  EXPECT_GT(s.mapping().revision, before);
  ASSERT_EQ(s.mapping().names.size(), 12u);
  EXPECT_EQ(s.mapping().take->frame_count(), 128);
  ASSERT_TRUE(s.Wait(s.Suggest()));
  EXPECT_EQ(s.mapping().correspondences.AssignedCount(), 12);
  EXPECT_EQ(s.mapping().CountIn(PairState::kSuggested), 12);
  EXPECT_TRUE(s.mapping().has_alignment);
  EXPECT_TRUE(LogHas(s, "auto-suggest: 12 of 12 markers proposed"));
  s.AcceptPair(0);
  EXPECT_EQ(s.mapping().pair_state[0], PairState::kAccepted);
  s.AcceptAllPairs();
  EXPECT_EQ(s.mapping().CountIn(PairState::kAccepted), 12);
  const perform::RbfFitSummary fit = s.FitRbf();
  EXPECT_TRUE(fit.converged);
  EXPECT_LT(fit.final_cost, 1e-6);  // no smoothing: the pairs are interpolated
  EXPECT_TRUE(s.mapping().Ready());
  EXPECT_TRUE(LogHas(s, "RBF (biharmonic): 12 centres"));
  // Any change to the pairs drops the RBF (it no longer matches them).
  s.ClearPair(3);
  EXPECT_FALSE(s.mapping().rbf.has_value());
  EXPECT_EQ(s.mapping().pair_state[3], PairState::kNone);
  EXPECT_EQ(s.mapping().correspondences.AssignedCount(), 11);
}

TEST(Session, AssigningAVertexTakenByAnotherMarkerUnassignsThatOne) {
  Session s;
  MapSyntheticTake(s);
  const int vertex_of_1 = *s.mapping().correspondences.VertexOf(1);
  const auto previous = s.AssignVertex(0, vertex_of_1);
  ASSERT_TRUE(previous.has_value());
  EXPECT_EQ(*previous, 1);
  EXPECT_EQ(*s.mapping().correspondences.VertexOf(0), vertex_of_1);
  EXPECT_FALSE(s.mapping().correspondences.VertexOf(1).has_value());
  EXPECT_EQ(s.mapping().pair_state[0], PairState::kManual);
  EXPECT_EQ(s.mapping().pair_state[1], PairState::kNone);
  // Out of range: nothing changes.
  const int revision = s.mapping().revision;
  EXPECT_FALSE(s.AssignVertex(99, 0).has_value());
  EXPECT_FALSE(s.AssignVertex(0, -1).has_value());
  EXPECT_EQ(s.mapping().revision, revision);
  // Fewer than four pairs: the fit refuses with a message.
  s.ClearAllPairs();
  s.AssignVertex(0, 10);
  s.AssignVertex(1, 20);
  const perform::RbfFitSummary fit = s.FitRbf();
  EXPECT_FALSE(s.mapping().rbf.has_value());
  EXPECT_FALSE(fit.message.empty());
}

TEST(Session, ProcessingTheTakeReproducesTheSyntheticPerformance) {
  Session s;
  MapSyntheticTake(s);
  const JobHandle h = s.ProcessTake();
  ASSERT_TRUE(s.Wait(h)) << h.message();
  const auto& rec = s.recording().recording;
  ASSERT_NE(rec, nullptr);
  ASSERT_EQ(rec->frame_count(), 128);
  EXPECT_EQ(rec->dof_names.size(), static_cast<size_t>(kDefaultRigDofs));
  EXPECT_EQ(rec->marker_names.size(), 12u);
  // Against the truth the take was made from: the solved face matches the true face. (The default
  // rig has more DOFs than 12 markers have coordinates, so the contractions themselves are not
  // unique; the surface they make is what must be recovered.)
  const auto& truth = s.mapping().take->true_dofs;
  ASSERT_EQ(truth.size(), 128u);
  double sum_sq = 0;
  size_t n = 0;
  std::vector<Eigen::Vector3f> solved_mesh, true_mesh;
  for (int f = 0; f < 128; f += 4) {
    EXPECT_LT(rec->frames[f].ik_rms_mm, 0.5) << "frame " << f;
    s.face().model->DeformGeometric(rec->frames[f].dofs, &solved_mesh);
    s.face().model->DeformGeometric(truth[f], &true_mesh);
    for (size_t i = 0; i < true_mesh.size(); ++i, ++n) sum_sq += (solved_mesh[i] - true_mesh[i]).squaredNorm();
  }
  EXPECT_LT(std::sqrt(sum_sq / n), 0.5) << "vertex RMS against the true face, mm";
  // The recorded frame on the face: frame 18 (mid-expression) differs from frame 2 (neutral).
  EXPECT_EQ(s.recording().shown_frame, 0);
  s.ShowRecordedFrame(2);
  const std::vector<double> neutral = s.pose().dofs;
  const int pose_revision = s.pose().revision;
  s.ShowRecordedFrame(18);
  EXPECT_EQ(s.recording().shown_frame, 18);
  EXPECT_GT(s.pose().revision, pose_revision);
  double change = 0;
  for (size_t d = 0; d < neutral.size(); ++d) change += std::abs(s.pose().dofs[d] - neutral[d]);
  EXPECT_GT(change, 0.2);
  s.ShowRecordedFrame(100000);  // clamped to the last frame
  EXPECT_EQ(s.recording().shown_frame, 127);
}

TEST(Session, TheLiveRunPlaysTheWholeTakeThroughTheWorker) {
  Session s;
  MapSyntheticTake(s);
  RunOptions options;
  options.speed = 2.0;  // 128 frames at 30 Hz in about 2 s
  ASSERT_TRUE(s.StartRun(options).ok);
  EXPECT_TRUE(s.run().running);
  for (int i = 0; i < 3000 && s.run().Active(); ++i) {
    s.Poll();
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  ASSERT_FALSE(s.run().Active());
  const auto& rec = s.recording().recording;
  ASSERT_NE(rec, nullptr);
  EXPECT_EQ(rec->frame_count() + s.run().Dropped(), 128);
  EXPECT_GT(rec->frame_count(), 64);
  EXPECT_FALSE(s.run().latency.empty());
  EXPECT_TRUE(LogHas(s, "performing: first frame on the face"));
  EXPECT_TRUE(LogHas(s, "recorded "));
  // The newest result is on the face.
  EXPECT_TRUE(s.run().current.has_value());
  EXPECT_EQ(s.pose().positions_mm.size(), s.face().rest.positions_mm.size());
}

TEST(Session, ExportsNeedAFolderAndWriteWhatTheyReport) {
  Session s;
  MapSyntheticTake(s);
  ASSERT_TRUE(s.Wait(s.ProcessTake()));
  const std::string dir = testing::ScratchDir("session_export");
  ExportOptions options;
  options.folder = dir + "/out";
  const JobHandle missing = s.Export(ExportKind::kCurves, options);
  EXPECT_FALSE(s.Wait(missing));
  EXPECT_NE(missing.message().find("the folder does not exist"), std::string::npos) << missing.message();
  EXPECT_FALSE(fs::exists(ExportPath(options, ExportKind::kCurves)));
  ASSERT_NE(s.recording().recording, nullptr);  // the recording stays
  fs::create_directories(options.folder);
  for (ExportKind kind : kExportKinds) {
    const JobHandle h = s.Export(kind, options);
    EXPECT_TRUE(s.Wait(h)) << ExportKindName(kind) << ": " << h.message();
    EXPECT_TRUE(fs::exists(ExportPath(options, kind))) << ExportPath(options, kind);
  }
  const io::ContractionCurves curves = io::ReadContractionCsv(ExportPath(options, ExportKind::kCurves));
  EXPECT_EQ(curves.times_s.size(), 128u);
  EXPECT_EQ(curves.dof_names.size(), static_cast<size_t>(kDefaultRigDofs));
  EXPECT_EQ(fs::path(ExportPath(options, ExportKind::kMarkers)).filename(), "performance_markers.c3d");
  options.marker_format = MarkerFormat::kTrc;
  EXPECT_EQ(fs::path(ExportPath(options, ExportKind::kMarkers)).filename(), "performance_markers.trc");
}

TEST(Session, ASavedSetupLoadsBackIntoAFreshSession) {
  const std::string dir = testing::ScratchDir("session_setup");
  Session a;
  MapSyntheticTake(a);
  a.SetIkSolver(perform::IkSolverKind::kJacobianTranspose);
  ASSERT_TRUE(a.SaveSetup(dir + "/setup.json").ok);
  Session b;
  ASSERT_TRUE(b.Wait(b.LoadMesh(DefaultFacePath())));
  ASSERT_TRUE(b.Wait(b.LoadSetup(dir + "/setup.json")));
  EXPECT_EQ(b.mapping().names, a.mapping().names);
  EXPECT_EQ(b.mapping().correspondences.AssignedCount(), 12);
  EXPECT_EQ(b.mapping().CountIn(PairState::kAccepted), 12);
  EXPECT_TRUE(b.mapping().Ready());
  EXPECT_EQ(b.ik().solver, perform::IkSolverKind::kJacobianTranspose);
  for (int i = 0; i < 12; ++i)
    EXPECT_EQ(b.mapping().correspondences.VertexOf(i), a.mapping().correspondences.VertexOf(i));
  EXPECT_FALSE(a.SaveSetup(dir + "/no/such/folder/setup.json").ok);
}

TEST(Session, PosesAreClampedAndExpressionsPoseTheFace) {
  Session s;
  ASSERT_TRUE(s.Wait(s.LoadMesh(DefaultFacePath())));
  std::vector<double> dofs(kDefaultRigDofs, 50.0);  // far out of range
  s.SetPose(dofs);
  for (int d = 0; d < kDefaultRigDofs; ++d) EXPECT_LE(s.pose().dofs[d], s.face().model->DofMax(d));
  const int revision = s.pose().revision;
  s.SetPose(std::vector<double>(3, 0.0));  // wrong size: ignored
  EXPECT_EQ(s.pose().revision, revision);
  EXPECT_TRUE(s.ShowExpression("joy", 0.8));
  EXPECT_NE(s.pose().dofs, s.face().model->RestDofs());
  EXPECT_FALSE(s.ShowExpression("boredom", 0.8));
  s.ResetPose();
  EXPECT_EQ(s.pose().dofs, s.face().model->RestDofs());
}

}  // namespace
}  // namespace facecap::session

namespace facecap::session {
namespace {

// Views of the 30-circle target projected through a known rig: the solve must find its baseline.
std::vector<calib::StereoObservation> SyntheticViews(const StereoRig& rig, const PlanarTarget& target, int count,
                                                     uint64_t seed) {
  std::vector<calib::StereoObservation> views;
  for (const Rigid3d& left_from_target : calib::RandomTargetPoses(rig, target, count, seed)) {
    calib::StereoObservation v;
    v.name = "view " + std::to_string(views.size());
    v.left.found = v.right.found = true;
    for (const Eigen::Vector3d& p : target.points_mm) {
      const Eigen::Vector3d in_left = left_from_target.R * p + left_from_target.t_mm;
      const Eigen::Vector3d in_right = rig.right_from_left.R * in_left + rig.right_from_left.t_mm;
      v.left.image_points_px.push_back(*rig.left.Project(in_left));
      v.right.image_points_px.push_back(*rig.right.Project(in_right));
    }
    v.left.features_seen = v.right.features_seen = static_cast<int>(target.points_mm.size());
    views.push_back(std::move(v));
  }
  return views;
}

TEST(Session, CalibrateSolvesTheRigOfSyntheticViewsAndFewViewsAreRefused) {
  const StereoRig truth = calib::ReferenceStereoRig();
  const PlanarTarget target = ParseTargetSpec("circles30");
  const cv::Size size(truth.left.width_px, truth.left.height_px);
  for (uint64_t seed : {1u, 2u}) {
    Session s;
    EXPECT_FALSE(s.calibration().result.has_value());
    const JobHandle h = s.Calibrate(SyntheticViews(truth, target, 8, seed), target, size, {});
    ASSERT_TRUE(s.Wait(h)) << h.message();
    ASSERT_TRUE(s.calibration().result.has_value());
    EXPECT_EQ(s.calibration().revision, 1);
    const calib::RigFile& rig = s.calibration().result->rig;
    EXPECT_NEAR(rig.rig.BaselineMm(), truth.BaselineMm(), 0.05) << "seed " << seed;
    EXPECT_LT(rig.errors.left_rms_px, 0.05);
    EXPECT_EQ(rig.target, "circles30");
    // Using it makes it the session's rig.
    s.UseRig(rig.rig, "");
    ASSERT_TRUE(s.rig().rig.has_value());
    EXPECT_EQ(s.rig().revision, 1);
  }
  Session s;
  // Too few views: the solve says how many it needs (as `facecap calibrate` reports it).
  const JobHandle few = s.Calibrate(SyntheticViews(truth, target, 2, 3), target, size, {});
  EXPECT_FALSE(s.Wait(few));
  EXPECT_TRUE(few.failed());
  EXPECT_NE(few.message().find("at least 3 views"), std::string::npos) << few.message();
  EXPECT_THROW(few.RethrowIfFailed(), Error);
  EXPECT_FALSE(s.calibration().result.has_value());
  const JobHandle none = s.Calibrate({}, target, size, {});
  EXPECT_TRUE(none.failed());
  EXPECT_THROW(s.WaitOrThrow(none), Error);
}

}  // namespace
}  // namespace facecap::session

namespace facecap::session {
namespace {

// Blue sticker samples and skin samples (BGR) with seeded noise: well apart, so the trained
// predicate must separate them almost perfectly.
std::vector<cv::Vec3b> Samples(cv::Vec3b centre, int count, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> noise(0.0, 6.0);
  std::vector<cv::Vec3b> out;
  for (int i = 0; i < count; ++i) {
    cv::Vec3b v;
    for (int c = 0; c < 3; ++c) v[c] = cv::saturate_cast<uchar>(centre[c] + noise(rng));
    out.push_back(v);
  }
  return out;
}

TEST(Session, AColourPredicateIsTrainedChosenAndRefusedWithReasons) {
  for (uint64_t seed : {1u, 7u}) {
    Session s;
    EXPECT_FALSE(s.colour().predicate.has_value());
    EXPECT_EQ(s.ColourInUse().name(), "blue");  // the default preset
    const JobHandle h = s.TrainColour(Samples({200, 70, 40}, 400, seed), Samples({120, 150, 210}, 400, seed + 1));
    ASSERT_TRUE(s.Wait(h)) << h.message();
    ASSERT_TRUE(s.colour().trained.has_value());
    EXPECT_EQ(s.ColourInUse().name(), "trained");
    ASSERT_TRUE(s.colour().trained_separability.has_value());
    EXPECT_GT(s.colour().trained_separability->recall, 0.95);
    EXPECT_LT(s.colour().trained_separability->false_positive_rate, 0.01);
    const int revision = s.colour().revision;
    EXPECT_TRUE(s.UseColourPreset("green").ok);
    EXPECT_EQ(s.ColourInUse().name(), "green");
    EXPECT_GT(s.colour().revision, revision);
    EXPECT_TRUE(s.UseTrainedColour().ok);
    EXPECT_EQ(s.ColourInUse().name(), "trained");
  }
  Session s;
  EXPECT_FALSE(s.UseTrainedColour().ok);  // nothing trained yet
  EXPECT_FALSE(s.UseColourPreset(testing::ScratchDir("session_colour") + "/none.json").ok);
  EXPECT_FALSE(s.colour().predicate.has_value());  // the failed choice changed nothing
  EXPECT_TRUE(s.TrainColour({}, Samples({120, 150, 210}, 10, 1)).failed());
}

// Recording a take (the Capture view's Record, `facecap record`): refused without a running
// source; from the first frame with SourceRequest::record_from_start, every frame of a finite
// source, with the synthetic source's true rig in take.json; finished into source().last_take.
TEST(Session, RecordingATakeFromItsFirstFrameKeepsEveryFrame) {
  const std::string dir = std::string(FACECAP_TEST_TMP) + "/session_record";
  std::filesystem::remove_all(dir);
  Session s;
  const Status none = s.StartRecording(TakeWriterOptions{dir + "/refused"});
  EXPECT_FALSE(none.ok);
  EXPECT_NE(none.message.find("source"), std::string::npos) << none.message;
  EXPECT_EQ(s.StopRecording().frames_written, 0);
  SourceRequest request = ParseSourceRequest("synth:3");
  request.frames = 4;
  request.loop = false;
  request.recorded_rate = false;
  TakeWriterOptions writer{dir + "/take"};
  writer.block_when_full = true;
  request.record_from_start = writer;
  ASSERT_TRUE(s.Wait(s.OpenSource(request)));
  EXPECT_EQ(s.source().recording_dir, dir + "/take");
  const auto busy = [&s] {
    const SessionState state = s.capture()->Stats().state;
    return state == SessionState::kOpening || state == SessionState::kRunning;
  };
  for (int i = 0; i < 5000 && busy(); ++i) std::this_thread::sleep_for(std::chrono::milliseconds(2));
  // Another recording while this one is open is refused.
  EXPECT_FALSE(s.StartRecording(TakeWriterOptions{dir + "/second"}).ok);
  const TakeWriterStats written = s.StopRecording();
  EXPECT_EQ(written.frames_written, 4);
  EXPECT_FALSE(written.failed) << written.error;
  EXPECT_EQ(s.source().last_take_dir, dir + "/take");
  EXPECT_TRUE(s.source().recording_dir.empty());
  EXPECT_TRUE(std::filesystem::exists(dir + "/take/take.json"));
  // The take plays back as a source with the frames recorded.
  SourceRequest back;
  back.choice = SourceChoice::kTake;
  back.take_dir = s.source().last_take_dir;
  back.loop = false;
  ASSERT_TRUE(s.Wait(s.OpenSource(back)));
  ASSERT_NE(s.source().playback, nullptr);
  for (int i = 0; i < 5000 && s.capture()->Stats().state == SessionState::kOpening; ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  EXPECT_EQ(s.capture()->Stats().info.frame_count, 4);
}

}  // namespace
}  // namespace facecap::session
