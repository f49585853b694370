// The issue-15 table as tests: each bad input or fault gives a non-zero exit, a message saying what
// and where, and leaves every output a previous run produced untouched.
#include <gtest/gtest.h>

#include <sys/wait.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <sstream>

#include "facecap/calib/rig_file.h"
#include "facecap/calib/synthetic_views.h"
#include "facecap/capture/target_renderer.h"
#include "facecap/core/file_io.h"
#include "facecap/core/mesh_io.h"
#include "facecap/io/marker_csv.h"
#include "test_util.h"
#include "tracking/synthetic_take.h"

namespace facecap {
namespace {

namespace fs = std::filesystem;

struct Outcome {
  int exit_code = -1;
  std::string output;
};

// Runs `facecap ARGS` under bash; `file_limit_kb` > 0 limits every file it writes to that size, so
// a write fails as on a full disk (EFBIG instead of ENOSPC).
Outcome Facecap(const std::string& args, const std::string& dir, int file_limit_kb = 0) {
  const std::string log = dir + "/log.txt";
  std::ofstream script(dir + "/run.sh");
  if (file_limit_kb > 0) script << "ulimit -f " << file_limit_kb << "\n";
  script << "exec '" << FACECAP_EXE << "' " << args << " > '" << log << "' 2>&1\n";
  script.close();
  const int status = std::system(("bash '" + dir + "/run.sh'").c_str());
  Outcome r;
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.output = ReadFileText(log);
  return r;
}

std::string Bytes(const std::string& path) { return ReadFileText(path); }

// A small rendered take (image sequences), its true rig and layout, in `dir`.
void MakeTake(const std::string& dir, int frames, int right_frames = -1) {
  fs::create_directories(dir + "/left");
  fs::create_directories(dir + "/right");
  const StereoRig rig = testing::TestRig(true);
  const MarkerLayout layout = testing::PaperLayout();
  for (int f = 0; f < frames; ++f) {
    const testing::TakeFrame t = testing::RenderTakeFrame(rig, layout, f, {});
    char name[32];
    std::snprintf(name, sizeof name, "%04d.png", f);
    cv::imwrite(dir + "/left/" + name, t.left);
    if (right_frames < 0 || f < right_frames) cv::imwrite(dir + "/right/" + name, t.right);
  }
  calib::RigFile rf;
  rf.rig = rig;
  rf.method = "truth";
  calib::SaveRig(dir + "/rig.yml", rf);
  WriteFileAtomically(dir + "/layout.json", MarkerLayoutToJson(layout).dump(1));
}

std::string TrackArgs(const std::string& dir, const std::string& rig = "rig.yml") {
  return "track --rig " + dir + "/" + rig + " --left '" + dir + "/left/*.png' --right '" + dir +
         "/right/*.png' --layout " + dir + "/layout.json --filter none --neutral-frames 2 --quiet";
}

// Full disk: `track` (CSV, C3D, TRC), `make-target`, `make-face --markers` and `calibrate`
// fail with a message and keep the previous outputs byte for byte, with no temporaries left.
TEST(Robustness, AFullDiskKeepsEveryPreviousOutput) {
  const std::string dir = testing::ScratchDir("robust_full_disk");
  MakeTake(dir, 6);
  const std::string outs = " --out " + dir + "/m.csv --c3d " + dir + "/m.c3d --trc " + dir + "/m.trc";
  ASSERT_EQ(Facecap(TrackArgs(dir) + outs, dir).exit_code, 0) << Facecap(TrackArgs(dir) + outs, dir).output;
  const std::string csv = Bytes(dir + "/m.csv"), c3d = Bytes(dir + "/m.c3d"), trc = Bytes(dir + "/m.trc");
  const Outcome full = Facecap(TrackArgs(dir) + outs, dir, 4);
  EXPECT_NE(full.exit_code, 0);
  EXPECT_NE(full.output.find("m.csv: write failed (File too large); " + dir + "/m.csv is unchanged"), std::string::npos)
      << full.output;
  EXPECT_EQ(Bytes(dir + "/m.csv"), csv);
  EXPECT_EQ(Bytes(dir + "/m.c3d"), c3d);
  EXPECT_EQ(Bytes(dir + "/m.trc"), trc);
  // TRC alone failing (the CSV fits): the TRC stays, the exit is not 0.
  const Outcome trc_only = Facecap(TrackArgs(dir) + " --out " + dir + "/small.csv --trc " + dir + "/m.trc", dir,
                                   static_cast<int>(csv.size() / 1024 + 1));
  if (trc.size() > csv.size() + 1024) {
    EXPECT_NE(trc_only.exit_code, 0) << trc_only.output;
    EXPECT_NE(trc_only.output.find("m.trc: write failed"), std::string::npos) << trc_only.output;
  }
  EXPECT_EQ(Bytes(dir + "/m.trc"), trc);

  ASSERT_EQ(Facecap("make-target --pattern circles30 --out " + dir + "/t.png --dpi 100", dir).exit_code, 0);
  const std::string png = Bytes(dir + "/t.png");
  const Outcome target = Facecap("make-target --pattern circles30 --out " + dir + "/t.png --dpi 100", dir, 1);
  EXPECT_EQ(target.exit_code, 1);
  EXPECT_NE(target.output.find("t.png: write failed"), std::string::npos) << target.output;
  EXPECT_EQ(Bytes(dir + "/t.png"), png);

  ASSERT_EQ(Facecap("make-face --out " + dir + "/f.obj --markers " + dir + "/l.json", dir).exit_code, 0);
  const std::string obj = Bytes(dir + "/f.obj"), lay = Bytes(dir + "/l.json");
  const Outcome face = Facecap("make-face --out " + dir + "/f.obj --markers " + dir + "/l.json", dir, 64);
  EXPECT_EQ(face.exit_code, 1);
  EXPECT_NE(face.output.find("f.obj: write failed"), std::string::npos) << face.output;
  EXPECT_EQ(Bytes(dir + "/f.obj"), obj);
  EXPECT_EQ(Bytes(dir + "/l.json"), lay);

  for (const auto& entry : fs::directory_iterator(dir))
    EXPECT_EQ(entry.path().string().find(kPartialFileMarker), std::string::npos) << entry.path();
}

// A truncated PNG at frame 4 costs that frame only: its markers are lost, the file is named, the
// frames before it are as they were. A take mostly damaged fails, and the previous CSV stays whole.
TEST(Robustness, ADamagedFrameCostsThatFrameAndAFailedRunLeavesThePreviousCsv) {
  const std::string dir = testing::ScratchDir("robust_truncated_png");
  MakeTake(dir, 12);
  ASSERT_EQ(Facecap(TrackArgs(dir) + " --out " + dir + "/m.csv", dir).exit_code, 0);
  const std::string csv = Bytes(dir + "/m.csv");
  const auto truncate = [&](int frame) {
    char name[32];
    std::snprintf(name, sizeof name, "/left/%04d.png", frame);
    const std::string png = Bytes(dir + name);
    WriteFileAtomically(dir + name, png.substr(0, png.size() / 3));
  };
  truncate(4);
  const Outcome r = Facecap(TrackArgs(dir) + " --out " + dir + "/damaged.csv", dir);
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("0004.png: cannot read the image: skipped"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("1 unreadable frames were skipped"), std::string::npos) << r.output;
  const std::string damaged = Bytes(dir + "/damaged.csv");
  const auto rows_of = [](const std::string& text, const std::string& frame) {
    std::string rows;
    for (size_t at = text.find("\n" + frame + ","); at != std::string::npos; at = text.find("\n" + frame + ",", at + 1))
      rows += text.substr(at, text.find('\n', at + 1) - at);
    return rows;
  };
  for (const char* frame : {"0", "1", "2", "3"}) EXPECT_EQ(rows_of(damaged, frame), rows_of(csv, frame)) << frame;
  const std::string lost = rows_of(damaged, "4");
  EXPECT_EQ(std::count(lost.begin(), lost.end(), '\n'), 12) << lost;
  EXPECT_EQ(lost.find(",tracked,"), std::string::npos) << lost;
  EXPECT_NE(rows_of(damaged, "5").find(",tracked,"), std::string::npos);

  for (int f = 1; f < 12; ++f) truncate(f);  // 11 of 12 frames: more than the 10 a take may lose
  const Outcome failed = Facecap(TrackArgs(dir) + " --out " + dir + "/m.csv", dir);
  EXPECT_EQ(failed.exit_code, 1);
  EXPECT_NE(failed.output.find("11 unreadable frames: giving up"), std::string::npos) << failed.output;
  EXPECT_EQ(Bytes(dir + "/m.csv"), csv);
}

// Mismatched left/right counts, a zero-baseline rig, and no markers in view: refused with a reason.
TEST(Robustness, TakesThatCannotTrackSayWhy) {
  const std::string dir = testing::ScratchDir("robust_take_shapes");
  MakeTake(dir, 6, 4);
  const Outcome counts = Facecap(TrackArgs(dir) + " --out " + dir + "/m.csv", dir);
  EXPECT_EQ(counts.exit_code, 1);
  EXPECT_NE(counts.output.find("matches 6 images but"), std::string::npos) << counts.output;
  EXPECT_NE(counts.output.find("matches 4 images"), std::string::npos) << counts.output;
  EXPECT_FALSE(fs::exists(dir + "/m.csv"));

  fs::remove(dir + "/left/0004.png");
  fs::remove(dir + "/left/0005.png");
  calib::RigFile rf = calib::LoadRig(dir + "/rig.yml");
  rf.rig.right_from_left.t_mm.setZero();
  rf.rig.right_from_left.R.setIdentity();
  calib::SaveRig(dir + "/zero.yml", rf);
  const Outcome zero = Facecap(TrackArgs(dir, "zero.yml") + " --out " + dir + "/m.csv", dir);
  EXPECT_EQ(zero.exit_code, 1);
  EXPECT_NE(zero.output.find("zero.yml: the baseline is 0"), std::string::npos) << zero.output;

  rf = calib::LoadRig(dir + "/rig.yml");
  rf.rig.right_from_left.t_mm = -rf.rig.right_from_left.t_mm;  // the right camera on the left
  calib::SaveRig(dir + "/swapped.yml", rf);
  const Outcome swapped = Facecap(TrackArgs(dir, "swapped.yml") + " --out " + dir + "/m.csv", dir);
  EXPECT_EQ(swapped.exit_code, 2);
  EXPECT_NE(swapped.output.find("never initialised"), std::string::npos) << swapped.output;
  EXPECT_NE(swapped.output.find("are the left and right images swapped?"), std::string::npos) << swapped.output;
}

// Numeric options out of range are refused before anything runs (no wrap, no truncation) and an
// existing output stays.
TEST(Robustness, NumericOptionsAreRangeChecked) {
  const std::string dir = testing::ScratchDir("robust_options");
  const Outcome frames = Facecap("synth --frames 4294967297 --out " + dir + "/take", dir);
  EXPECT_EQ(frames.exit_code, 1);
  EXPECT_NE(frames.output.find("--frames must be between 1 and 1000000, got 4294967297"), std::string::npos)
      << frames.output;
  EXPECT_FALSE(fs::exists(dir + "/take"));
  WriteFileAtomically(dir + "/face.obj", "previous\n");
  const Outcome negative = Facecap("face --mode physical --frames -5 --out " + dir + "/face.obj", dir);
  EXPECT_EQ(negative.exit_code, 1);
  EXPECT_NE(negative.output.find("--frames must be between 1 and 1000000, got -5"), std::string::npos)
      << negative.output;
  EXPECT_EQ(Bytes(dir + "/face.obj"), "previous\n");
  MakeTake(dir, 2);
  for (const char* bad : {"--fps nan", "--fps 0", "--fps 30x", "--neutral-frames 1e3"}) {
    const Outcome r = Facecap(TrackArgs(dir) + " --out " + dir + "/o.csv " + bad, dir);
    EXPECT_EQ(r.exit_code, 1) << bad;
    EXPECT_NE(r.output.find("facecap track: error: --"), std::string::npos) << bad << ": " << r.output;
  }
  const Outcome keys = Facecap("perform --markers m.csv --out o.glb --max-keyframes -1", dir);
  EXPECT_NE(keys.output.find("--max-keyframes must be >= 0"), std::string::npos) << keys.output;
}

// Bad meshes through the command line: the message names the file and the problem.
TEST(Robustness, BadMeshesAreRefusedByTheCommands) {
  const std::string dir = testing::ScratchDir("robust_meshes");
  std::string obj = "v 0 0 0\nv 100 0 0\nv 100 100 0\nv 0 100 0\nf 1 2 3\n";
  for (int i = 0; i < 347; ++i) obj += "f 1 2 " + std::to_string(10 + i) + "\n";
  WriteFileAtomically(dir + "/range.obj", obj);
  WriteFileAtomically(dir + "/out.obj", "previous\n");
  const Outcome r = Facecap("face --mesh " + dir + "/range.obj --out " + dir + "/out.obj", dir);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("range.obj: 347 faces refer to vertices that do not exist"), std::string::npos) << r.output;
  EXPECT_EQ(Bytes(dir + "/out.obj"), "previous\n");
}

// Calibration: four copies of one view and three identical images are refused naming the views;
// a 1x1 image gets facecap's message, not OpenCV's assertion text.
TEST(Robustness, DegenerateCalibrationInputIsRefused) {
  const std::string dir = testing::ScratchDir("robust_calibration");
  const StereoRig rig = calib::ReferenceStereoRig();
  const PlanarTarget target = ParseTargetSpec("circles30");
  const auto poses = calib::RandomTargetPoses(rig, target, 1, 3);
  capture::TargetRenderOptions o;
  o.noise_sigma = 0.0;
  const cv::Mat left = capture::RenderTarget(target, rig.left, poses[0], o);
  const cv::Mat right = capture::RenderTarget(target, rig.right, rig.right_from_left * poses[0], o);
  for (int i = 0; i < 4; ++i) {
    cv::imwrite(dir + "/same_l" + std::to_string(i) + ".png", left);
    cv::imwrite(dir + "/same_r" + std::to_string(i) + ".png", right);
  }
  WriteFileAtomically(dir + "/rig.yml", "previous\n");
  const std::string base = "calibrate --method zhang --pattern circles30 --out " + dir + "/rig.yml";
  const Outcome same = Facecap(base + " --left '" + dir + "/same_l*.png' --right '" + dir + "/same_r*.png'", dir);
  EXPECT_EQ(same.exit_code, 1);
  EXPECT_NE(same.output.find("in different poses, got 1 of 4"), std::string::npos) << same.output;
  EXPECT_NE(same.output.find("the same target pose as " + dir + "/same_l0.png"), std::string::npos) << same.output;
  EXPECT_EQ(Bytes(dir + "/rig.yml"), "previous\n");

  // Three views of one tilt, the target only slid sideways: parallel planes, degenerate.
  for (int i = 0; i < 3; ++i) {
    Rigid3d slid = poses[0];
    slid.t_mm += Eigen::Vector3d(12.0 * (i - 1), 6.0 * (i - 1), 0);
    cv::imwrite(dir + "/slid_l" + std::to_string(i) + ".png", capture::RenderTarget(target, rig.left, slid, o));
    cv::imwrite(dir + "/slid_r" + std::to_string(i) + ".png",
                capture::RenderTarget(target, rig.right, rig.right_from_left * slid, o));
  }
  const Outcome slid = Facecap(base + " --left '" + dir + "/slid_l*.png' --right '" + dir + "/slid_r*.png'", dir);
  EXPECT_EQ(slid.exit_code, 1);
  EXPECT_NE(slid.output.find("the target is tilted alike in all 3 views"), std::string::npos) << slid.output;
  EXPECT_NE(slid.output.find("slid_l"), std::string::npos) << slid.output;
  EXPECT_EQ(Bytes(dir + "/rig.yml"), "previous\n");

  cv::imwrite(dir + "/tiny_l.png", cv::Mat(1, 1, CV_8UC1, cv::Scalar(0)));
  cv::imwrite(dir + "/tiny_r.png", cv::Mat(1, 1, CV_8UC1, cv::Scalar(0)));
  const Outcome tiny = Facecap(base + " --left " + dir + "/tiny_l.png --right " + dir + "/tiny_r.png", dir);
  EXPECT_EQ(tiny.exit_code, 1);
  EXPECT_NE(tiny.output.find("the image is 1x1 px"), std::string::npos) << tiny.output;
  EXPECT_EQ(tiny.output.find("Assertion"), std::string::npos) << tiny.output;
  EXPECT_EQ(Bytes(dir + "/rig.yml"), "previous\n");
}

// A full disk while calibrating: the previous rig stays, exit 1 with the message.
TEST(Robustness, CalibrateOnAFullDiskKeepsThePreviousRig) {
  const std::string dir = testing::ScratchDir("robust_calibrate_full");
  const StereoRig rig = calib::ReferenceStereoRig();
  const PlanarTarget target = ParseTargetSpec("circles30");
  const auto poses = calib::RandomTargetPoses(rig, target, 6, 21);
  capture::TargetRenderOptions o;
  o.noise_sigma = 1.0;
  for (size_t i = 0; i < poses.size(); ++i) {
    cv::imwrite(dir + "/l" + std::to_string(i) + ".png", capture::RenderTarget(target, rig.left, poses[i], o));
    cv::imwrite(dir + "/r" + std::to_string(i) + ".png",
                capture::RenderTarget(target, rig.right, rig.right_from_left * poses[i], o));
  }
  WriteFileAtomically(dir + "/rig.yml", "previous\n");
  const Outcome r = Facecap("calibrate --method zhang --pattern circles30 --left '" + dir + "/l*.png' --right '" + dir +
                                "/r*.png' --out " + dir + "/rig.yml",
                            dir, 1);
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("rig.yml: write failed"), std::string::npos) << r.output;
  EXPECT_EQ(Bytes(dir + "/rig.yml"), "previous\n");
}

}  // namespace
}  // namespace facecap

namespace facecap {
namespace {

// `face --mesh` on a mesh away from the default face's place, in cm: the rig is carried onto it (as
// `perform` does) and the result is written in cm, matching the default face's deformation moved.
TEST(Robustness, FaceCarriesTheRigAndKeepsTheInputsUnits) {
  const std::string dir = testing::ScratchDir("robust_face_units");
  const std::string default_face = std::string(FACECAP_SOURCE_DIR) + "/assets/faces/default_face.obj";
  const Mesh rest = LoadMesh(default_face, {MeshUnits::kMillimetres});
  Mesh moved = rest;
  const Eigen::Vector3f offset_mm(500, 0, 0);
  for (auto& p : moved.positions_mm) p = (p + offset_mm) / 10.f;  // in cm, 500 mm to the side
  SaveObj(moved, dir + "/moved_cm.obj");
  ASSERT_EQ(Facecap("face --expression joy --out " + dir + "/joy.obj", dir).exit_code, 0);
  const Outcome r = Facecap("face --mesh " + dir + "/moved_cm.obj --expression joy --out " + dir + "/joy_cm.obj", dir);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("in cm as the input"), std::string::npos) << r.output;
  const Mesh joy = LoadMesh(dir + "/joy.obj", {MeshUnits::kMillimetres});
  const Mesh joy_cm = LoadMesh(dir + "/joy_cm.obj", {MeshUnits::kMillimetres});  // raw numbers: cm
  ASSERT_EQ(joy.VertexCount(), joy_cm.VertexCount());
  double worst_mm = 0, moved_mm = 0;
  for (int v = 0; v < joy.VertexCount(); ++v) {
    worst_mm = std::max(worst_mm,
                        static_cast<double>((joy_cm.positions_mm[v] * 10.f - offset_mm - joy.positions_mm[v]).norm()));
    moved_mm = std::max(moved_mm, static_cast<double>((joy.positions_mm[v] - rest.positions_mm[v]).norm()));
  }
  EXPECT_GT(moved_mm, 1.0);  // joy deforms the face ...
  // ... alike on both (the carried rig is re-fitted to the mesh, not copied: within 10 %; the default
  // rig applied where the face is not would leave the moved face undeformed, a difference of 100 %).
  EXPECT_LT(worst_mm, 0.1 * moved_mm) << "largest difference " << worst_mm << " mm of " << moved_mm;
}

}  // namespace
}  // namespace facecap
