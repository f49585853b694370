// A command and the studio take the same path: each command runs the session's operations, so
// what `facecap track` / `facecap face` / `facecap perform` write equals what the studio's session
// makes of the same input through the operations its steps issue (the Track step's live tracker,
// the Face step's mesh and expression, the Map step's suggestion and RBF, Perform's Process take,
// the Export step). Known truth: a rendered take through a known rig; the default face performing
// known contractions.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <sstream>
#include <thread>

#include "facecap/calib/rig_file.h"
#include "facecap/capture/image_sequence_source.h"
#include "facecap/core/mesh_io.h"
#include "facecap/face/muscle_rig.h"
#include "facecap/io/contraction_csv.h"
#include "facecap/io/gltf_export.h"
#include "facecap/io/marker_csv.h"
#include "facecap/perform/face_loading.h"
#include "facecap/perform/setup_file.h"
#include "facecap/session/session.h"
#include "performed_take.h"
#include "rom_take_csv.h"
#include "tracking/synthetic_take.h"

namespace facecap {
namespace {

namespace fs = std::filesystem;

int RunFacecap(const std::string& args, const std::string& log) {
  return std::system((std::string(FACECAP_EXE) + " " + args + " > " + log + " 2>&1").c_str());
}

TEST(CommandPaths, TrackWritesWhatTheStudiosLiveTrackerFindsFrameForFrame) {
  const fs::path dir = fs::path(FACECAP_TEST_TMP) / "command_paths_track";
  fs::remove_all(dir);
  fs::create_directories(dir / "left");
  fs::create_directories(dir / "right");
  const StereoRig rig = testing::TestRig(true);
  const MarkerLayout layout = testing::PaperLayout();
  const int frames = 6;
  testing::TakeOptions o;
  o.expression_mm = 3;
  std::vector<testing::TakeFrame> truth;
  for (int f = 0; f < frames; ++f) {
    truth.push_back(testing::RenderTakeFrame(rig, layout, f, o, 3));
    char name[32];
    std::snprintf(name, sizeof name, "%04d.png", f);
    cv::imwrite((dir / "left" / name).string(), truth.back().left);
    cv::imwrite((dir / "right" / name).string(), truth.back().right);
  }
  calib::RigFile rf;
  rf.rig = rig;
  rf.method = "truth";
  calib::SaveRig((dir / "rig.yml").string(), rf);
  std::ofstream((dir / "layout.json").string()) << MarkerLayoutToJson(layout).dump(1);
  const std::string left = (dir / "left/*.png").string(), right = (dir / "right/*.png").string();
  ASSERT_EQ(RunFacecap("track --rig " + (dir / "rig.yml").string() + " --left '" + left + "' --right '" + right +
                           "' --layout " + (dir / "layout.json").string() + " --filter none --neutral-frames 3 --out " +
                           (dir / "m.csv").string(),
                       (dir / "log.txt").string()),
            0);
  const auto rows = ReadMarkerCsv((dir / "m.csv").string());
  ASSERT_EQ(rows.size(), static_cast<size_t>(frames * layout.size()));

  // The studio: open the take as the source (Capture), the rig (Calibrate's load), the layout
  // and filter (Track); the Track step hands each frame to the live tracker.
  session::Session s;
  session::SourceRequest request;
  request.choice = session::SourceChoice::kFiles;
  request.left_path = left;
  request.right_path = right;
  ASSERT_TRUE(s.Wait(s.OpenSource(request)));
  s.UseRig(calib::LoadRig((dir / "rig.yml").string()).rig, (dir / "rig.yml").string());
  ASSERT_TRUE(s.UseTrackingLayout((dir / "layout.json").string()).ok);
  TrackerOptions options;
  options.filter.kind = FilterKind::kNone;
  options.neutral_frames = 3;
  s.SetTrackerOptions(options);
  s.SetTrackingFromCapture(false);  // every frame in order, handed over as the view does without a tap
  ImageSequenceSource files(left, right, 30.0);
  ASSERT_TRUE(files.Open().ok());
  ASSERT_TRUE(files.Start().ok());
  for (int f = 0; f < frames; ++f) {
    StereoFrame frame;
    ASSERT_TRUE(files.Read(&frame).ok());
    s.TrackFrame(frame, f, perform::CaptureClock());
    for (int i = 0; i < 3000 && s.markers().frame_index != frame.index; ++i) {
      s.Poll();
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
    ASSERT_EQ(s.markers().frame_index, frame.index);
    const auto& snap = *s.tracking().snapshot;
    for (int i = 0; i < layout.size(); ++i) {
      const MarkerCsvRow& row = rows[f * layout.size() + i];
      ASSERT_EQ(row.marker, layout.markers[i].name);
      const TrackedMarker& m = snap.result.markers[i];
      EXPECT_EQ(row.status, MarkerStatusName(m.status));
      ASSERT_TRUE(row.point_in_left_mm && m.point_in_left_mm);
      // The CSV keeps 4 decimals.
      EXPECT_LT((*row.point_in_left_mm - *m.point_in_left_mm).cwiseAbs().maxCoeff(), 6e-5) << row.marker;
      EXPECT_LT((*m.point_in_left_mm - truth[f].in_camera[i]).norm(), 0.3);
    }
  }
}

TEST(CommandPaths, FaceWritesTheFaceStepsExpression) {
  const fs::path dir = fs::path(FACECAP_TEST_TMP) / "command_paths_face";
  fs::remove_all(dir);
  fs::create_directories(dir);
  for (const auto& [expression, intensity] : {std::pair<std::string, double>{"joy", 0.6}, {"surprise", 1.0}}) {
    const std::string out = (dir / (expression + ".obj")).string();
    ASSERT_EQ(
        RunFacecap("face --expression " + expression + " --intensity " + std::to_string(intensity) + " --out " + out,
                   (dir / "log.txt").string()),
        0);
    const Mesh written = LoadMesh(out, {MeshUnits::kMillimetres});
    // The studio's Face step: the default face (Session::LoadMesh), the expression shown.
    session::Session s;
    ASSERT_TRUE(s.Wait(s.LoadMesh(session::DefaultFacePath())));
    ASSERT_TRUE(s.ShowExpression(expression, intensity));
    std::vector<Eigen::Vector3f> posed;
    s.face().model->DeformGeometric(s.pose().dofs, &posed);
    ASSERT_EQ(written.positions_mm.size(), posed.size());
    double worst_mm = 0, moved_mm = 0;
    for (size_t v = 0; v < posed.size(); ++v) {
      worst_mm = std::max(worst_mm, static_cast<double>((written.positions_mm[v] - posed[v]).norm()));
      moved_mm = std::max(moved_mm, static_cast<double>((posed[v] - s.face().rest.positions_mm[v]).norm()));
    }
    EXPECT_LT(worst_mm, 1e-3) << expression;  // the OBJ's text precision
    EXPECT_GT(moved_mm, 1.0) << expression;   // the expression moved the face
  }
}

TEST(CommandPaths, PerformWritesWhatTheStudiosSessionRecordsAndExports) {
  const fs::path dir = fs::path(FACECAP_TEST_TMP) / "command_paths_perform";
  fs::remove_all(dir);
  fs::create_directories(dir / "studio");
  const auto model = perform::LoadFaceModel();
  const int frames = 14;
  std::vector<std::vector<double>> truth;
  const std::string csv = testing::WritePerformedTake(*model, dir.string(), frames, &truth);
  const std::string glb = (dir / "cli.glb").string(), curves_csv = (dir / "cli_curves.csv").string();
  const std::string arkit_csv = (dir / "cli_arkit.csv").string(), setup = (dir / "setup.json").string();
  ASSERT_EQ(RunFacecap("perform --markers " + csv + " --out " + glb + " --curves " + curves_csv + " --arkit-csv " +
                           arkit_csv + " --save-setup " + setup,
                       (dir / "log.txt").string()),
            0);

  // The studio: the default face (Face), the take, auto-suggest accepted and the RBF (Map),
  // Process take (Perform) with the corrective layer, and the Export step's curves, .glb and ARKit CSV.
  session::Session s;
  ASSERT_TRUE(s.Wait(s.LoadMesh(session::DefaultFacePath())));
  ASSERT_TRUE(s.Wait(s.LoadTake(csv)));
  ASSERT_TRUE(s.Wait(s.Suggest()));
  s.AcceptAllPairs();
  ASSERT_TRUE(s.FitRbf().converged);
  session::ProcessOptions process;
  process.corrective = true;  // as the command does by default (the surface layer after the IK)
  ASSERT_TRUE(s.Wait(s.ProcessTake(process)));
  session::ExportOptions options;
  options.folder = (dir / "studio").string();
  for (session::ExportKind kind :
       {session::ExportKind::kCurves, session::ExportKind::kGlb, session::ExportKind::kArkitCsv}) {
    const session::JobHandle h = s.Export(kind, options);
    ASSERT_TRUE(s.Wait(h)) << h.message();
  }
  const io::ContractionCurves cli = io::ReadContractionCsv(curves_csv);
  const io::ContractionCurves studio = io::ReadContractionCsv(ExportPath(options, session::ExportKind::kCurves));
  ASSERT_EQ(cli.values.size(), static_cast<size_t>(frames));
  ASSERT_EQ(studio.values.size(), cli.values.size());
  EXPECT_EQ(studio.dof_names, cli.dof_names);
  EXPECT_EQ(studio.extra_names, cli.extra_names);
  double worst_dof = 0, worst_extra = 0, worst_truth = 0;
  for (int f = 0; f < frames; ++f) {
    for (size_t d = 0; d < cli.values[f].size(); ++d) {
      worst_dof = std::max(worst_dof, std::abs(cli.values[f][d] - studio.values[f][d]));
      worst_truth = std::max(worst_truth, std::abs(cli.values[f][d] - truth[f][d]));
    }
    for (size_t c = 0; c < cli.extra_values[f].size(); ++c)
      worst_extra = std::max(worst_extra, std::abs(cli.extra_values[f][c] - studio.extra_values[f][c]));
  }
  EXPECT_LT(worst_dof, 1e-6);    // the CSV's text precision: the same solve
  EXPECT_LT(worst_extra, 1e-6);  // the same ARKit channels and head pose
  EXPECT_LT(worst_truth, 0.15);  // and it is the performance (noise-free markers)
  // The same face in both .glb files (the compact basis, the corrective layer spread again).
  const io::GlbAnimation a = io::ReadAnimatedGlb(glb);
  const io::GlbAnimation b = io::ReadAnimatedGlb(ExportPath(options, session::ExportKind::kGlb));
  double worst_mm = 0;
  for (int f : {0, 5, 9, 13}) {
    const auto pa = a.PositionsAt(f / 30.0), pb = b.PositionsAt(f / 30.0);
    ASSERT_EQ(pa.size(), pb.size());
    for (size_t v = 0; v < pa.size(); ++v) worst_mm = std::max(worst_mm, static_cast<double>((pa[v] - pb[v]).norm()));
  }
  EXPECT_LT(worst_mm, 1e-3);
  std::ifstream in_a(arkit_csv), in_b(ExportPath(options, session::ExportKind::kArkitCsv));
  std::stringstream text_a, text_b;
  text_a << in_a.rdbuf();
  text_b << in_b.rdbuf();
  EXPECT_EQ(text_a.str(), text_b.str());

  // The setup the command saved opens in the studio with the same pairs, RBF and IK settings.
  session::Session again;
  ASSERT_TRUE(again.Wait(again.LoadSetup(setup)));
  EXPECT_TRUE(again.mapping().Ready());
  EXPECT_EQ(again.mapping().names, s.mapping().names);
  for (int i = 0; i < s.mapping().correspondences.marker_count(); ++i)
    EXPECT_EQ(again.mapping().correspondences.VertexOf(i), s.mapping().correspondences.VertexOf(i));
  EXPECT_EQ(again.ik().corrective.kind, perform::CorrectiveKind::kSurface);
}

TEST(CommandPaths, FitRigWritesTheRigThePerformViewsActorFitMakes) {
  const fs::path dir = fs::path(FACECAP_TEST_TMP) / "command_paths_fit_rig";
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::string take = (dir / "rom.csv").string(), rig = (dir / "rig.json").string();
  const std::string setup = (dir / "setup.json").string();
  const int holds = testing::WriteRomTakeCsv(*perform::LoadFaceModel(), take, 2);
  ASSERT_EQ(
      RunFacecap("fit-rig --take " + take + " --out " + rig + " --save-setup " + setup, (dir / "log.txt").string()), 0);
  // The studio: the default face (Face), the take, auto-suggest accepted and the RBF (Map), the
  // Perform view's Actor fit with the holds found.
  session::Session s;
  ASSERT_TRUE(s.Wait(s.LoadMesh(session::DefaultFacePath())));
  ASSERT_TRUE(s.Wait(s.LoadTake(take)));
  ASSERT_TRUE(s.Wait(s.Suggest()));
  s.AcceptAllPairs();
  ASSERT_TRUE(s.FitRbf().converged);
  ASSERT_TRUE(s.Wait(s.FitActorRig({})));
  ASSERT_EQ(s.face().actor_fit_result->holds.size(), static_cast<size_t>(holds));
  // The same rig, to the file's text.
  EXPECT_EQ(face::MuscleRigToJsonText(face::LoadMuscleRig(rig)), face::MuscleRigToJsonText(s.face().model->rig()));
  // The setup the command saved opens in the studio with the fitted rig and the fit's record.
  session::Session again;
  ASSERT_TRUE(again.Wait(again.LoadSetup(setup)));
  EXPECT_EQ(face::MuscleRigToJsonText(again.face().model->rig()), face::MuscleRigToJsonText(s.face().model->rig()));
  ASSERT_TRUE(again.face().actor_fit.is_object());
  EXPECT_EQ(again.face().actor_fit["final_rms_mm"], s.face().actor_fit["final_rms_mm"]);
  EXPECT_EQ(again.face().model, again.face().actor_fit_model);
}

TEST(CommandPaths, RecordWritesTheTakeTheCaptureViewRecords) {
  const fs::path dir = fs::path(FACECAP_TEST_TMP) / "command_paths_record";
  fs::remove_all(dir);
  fs::create_directories(dir / "left");
  fs::create_directories(dir / "right");
  const StereoRig rig = testing::TestRig(true);
  for (int f = 0; f < 3; ++f) {
    const testing::TakeFrame frame = testing::RenderTakeFrame(rig, testing::PaperLayout(), f, {}, 3);
    char name[32];
    std::snprintf(name, sizeof name, "%04d.png", f);
    cv::imwrite((dir / "left" / name).string(), frame.left);
    cv::imwrite((dir / "right" / name).string(), frame.right);
  }
  const std::string left = (dir / "left/*.png").string(), right = (dir / "right/*.png").string();
  ASSERT_EQ(RunFacecap("record --source 'files:" + left + "," + right + "' --out " + (dir / "cli").string(),
                       (dir / "log.txt").string()),
            0);
  // The studio: open the files (Capture), Record from the first frame, Stop.
  session::Session s;
  session::SourceRequest request = session::ParseSourceRequest("files:" + left + "," + right);
  request.loop = false;
  request.recorded_rate = false;
  TakeWriterOptions writer{(dir / "studio").string()};
  writer.block_when_full = true;
  writer.queue_capacity = 32;
  request.record_from_start = writer;
  ASSERT_TRUE(s.Wait(s.OpenSource(request)));
  const auto busy = [&s] {
    const SessionState state = s.capture()->Stats().state;
    return state == SessionState::kOpening || state == SessionState::kRunning;
  };
  for (int i = 0; i < 5000 && busy(); ++i) std::this_thread::sleep_for(std::chrono::milliseconds(2));
  EXPECT_EQ(s.StopRecording().frames_written, 3);
  // Frame for frame the same files (the PNGs are lossless: the same bytes).
  for (const char* side : {"left", "right"})
    for (const auto& entry : fs::directory_iterator(dir / "cli" / side)) {
      const fs::path other = dir / "studio" / side / entry.path().filename();
      ASSERT_TRUE(fs::exists(other)) << other;
      std::ifstream a(entry.path(), std::ios::binary), b(other, std::ios::binary);
      std::stringstream ta, tb;
      ta << a.rdbuf();
      tb << b.rdbuf();
      EXPECT_EQ(ta.str(), tb.str()) << entry.path();
    }
  std::ifstream ta((dir / "cli/timestamps.csv").string()), tb((dir / "studio/timestamps.csv").string());
  std::stringstream sa, sb;
  sa << ta.rdbuf();
  sb << tb.rdbuf();
  EXPECT_EQ(sa.str(), sb.str());
}

}  // namespace
}  // namespace facecap
