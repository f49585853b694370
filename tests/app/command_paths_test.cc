// A command and the studio take the same path: each command runs the session's operations, so
// what `facecap track` / `facecap face` write equals what the studio's session makes of the same
// input through the operations its steps issue (the Track step's live tracker, the Face step's
// mesh and expression). Known truth: a rendered take through a known rig; the default face.
#include <gtest/gtest.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <thread>

#include "facecap/calib/rig_file.h"
#include "facecap/capture/image_sequence_source.h"
#include "facecap/core/mesh_io.h"
#include "facecap/io/marker_csv.h"
#include "facecap/session/session.h"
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

}  // namespace
}  // namespace facecap
