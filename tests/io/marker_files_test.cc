// CSV, C3D and TRC marker files, checked by reading them back (C3D against the specification:
// header words, parameter section, float scale, residual and camera-mask semantics).
#include <gtest/gtest.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>

#include "facecap/core/error.h"
#include "facecap/io/c3d_reader.h"
#include "facecap/io/c3d_writer.h"
#include "facecap/io/marker_csv.h"
#include "facecap/io/trc_writer.h"

namespace facecap {
namespace {

std::string Tmp(const std::string& name) {
  const std::string dir = std::string(FACECAP_TEST_TMP) + "/io_markers";
  std::filesystem::create_directories(dir);
  return dir + "/" + name;
}

const std::vector<std::string> kLabels = {"forehead", "nose_base", "chin"};

// 6 frames: chin carried in frames 2-3 and lost in frame 4; nose has a 1.234 px reprojection error.
std::vector<TrackedFrame> Frames() {
  std::vector<TrackedFrame> out;
  for (int f = 0; f < 6; ++f) {
    TrackedFrame tf;
    tf.index = f;
    tf.time_s = f / 30.0;
    tf.template_initialised = true;
    for (int m = 0; m < 3; ++m) {
      TrackedMarker tm;
      tm.status = MarkerStatus::kTracked;
      tm.point_in_left_mm = Eigen::Vector3d(10.0 * m + 0.125 * f, -20.5 + m, 650.25 + f);
      tm.point_in_head_mm = Eigen::Vector3d(m, 2.0 * m, 3.0 * m + 0.01 * f);
      tm.divergence_mm = Eigen::Vector3d(0.01 * f, 0, 0);
      tm.reprojection_error_px = m == 1 ? 1.234 : 0.05;
      tm.left_px = Eigen::Vector2d(100 + m, 200 + f);
      tm.right_px = Eigen::Vector2d(80 + m, 201 + f);
      if (m == 2 && (f == 2 || f == 3)) tm.status = MarkerStatus::kCarried;
      if (m == 2 && f == 4) {
        tm.status = MarkerStatus::kLost;
        tm.point_in_left_mm.reset();
        tm.point_in_head_mm.reset();
      }
      tf.markers.push_back(tm);
    }
    out.push_back(tf);
  }
  return out;
}

TEST(MarkerCsv, WritesTheIssueColumnsAndReadsBack) {
  const std::string path = Tmp("markers.csv");
  {
    MarkerCsvWriter w(path, kLabels);
    for (const auto& f : Frames()) w.Write(f);
    w.Close();
  }
  std::ifstream in(path);
  std::string header;
  std::getline(in, header);
  EXPECT_EQ(header.rfind("frame,time_s,marker,x_mm,y_mm,z_mm,status", 0), 0u);
  const auto rows = ReadMarkerCsv(path);
  ASSERT_EQ(rows.size(), 18u);
  EXPECT_EQ(rows[3 * 2 + 2].status, "carried");
  EXPECT_EQ(rows[3 * 4 + 2].status, "lost");
  EXPECT_FALSE(rows[3 * 4 + 2].point_in_left_mm);
  EXPECT_FALSE(rows[3 * 2 + 2].reprojection_error_px);  // not tracked: no reprojection error
  EXPECT_NEAR(*rows[4].reprojection_error_px, 1.234, 1e-9);
  EXPECT_NEAR(rows[3 * 5 + 1].point_in_left_mm->z(), 655.25, 1e-9);
  EXPECT_NEAR(rows[3 * 5 + 1].time_s, 5 / 30.0, 1e-6);
  EXPECT_NEAR(rows[3 * 5 + 1].right_px->y(), 206, 1e-9);
  // Bad input.
  EXPECT_THROW(MarkerCsvWriter(Tmp("x.csv"), {"a,b"}), Error);
  EXPECT_THROW(MarkerCsvWriter("/nonexistent_dir/x.csv", kLabels), Error);
  MarkerCsvWriter w(Tmp("y.csv"), {"only"});
  EXPECT_THROW(w.Write(Frames()[0]), Error);
  std::ofstream(Tmp("bad.csv")) << "frame,time_s,marker,x_mm,y_mm,z_mm,status\n0,0,a,1,2,zz,tracked\n";
  try {
    ReadMarkerCsv(Tmp("bad.csv"));
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("line 2, column 6"), std::string::npos);
  }
}

uint16_t Word(const std::vector<uint8_t>& b, int word_1based) {
  return b[2 * (word_1based - 1)] | (b[2 * (word_1based - 1) + 1] << 8);
}
float FloatAt(const std::vector<uint8_t>& b, size_t offset) {
  float f;
  std::memcpy(&f, b.data() + offset, 4);
  return f;
}

TEST(C3d, HeaderParametersScaleAndResidualsFollowTheSpecification) {
  const MarkerTrajectories t = TrajectoriesFromTrackedFrames(kLabels, Frames(), 30.0);
  const std::string path = Tmp("markers.c3d");
  WriteC3d(path, t);
  std::ifstream in(path, std::ios::binary);
  const std::vector<uint8_t> b((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  ASSERT_EQ(b.size() % 512, 0u);
  // Header words (spec, "The header section").
  EXPECT_EQ(b[0], 2);                               // parameters start at block 2
  EXPECT_EQ(b[1], 0x50);                            // key
  EXPECT_EQ(Word(b, 2), 3);                         // points
  EXPECT_EQ(Word(b, 3), 0);                         // analog
  EXPECT_EQ(Word(b, 4), 1);                         // first frame
  EXPECT_EQ(Word(b, 5), 6);                         // last frame
  EXPECT_FLOAT_EQ(FloatAt(b, 12), kC3dPointScale);  // words 7-8, negative = float data
  const int data_start = Word(b, 9);
  EXPECT_FLOAT_EQ(FloatAt(b, 20), 30.0f);  // words 11-12
  EXPECT_EQ(Word(b, 150), 12345);
  // Parameter section header: processor type Intel.
  EXPECT_EQ(b[512 + 1], 0x50);
  EXPECT_EQ(b[512 + 3], 84);
  EXPECT_EQ(data_start, 2 + b[512 + 2]);

  const C3dFile c = ReadC3d(path);
  EXPECT_EQ(c.parameters.at("POINT:USED").Number(), 3);
  EXPECT_FLOAT_EQ(static_cast<float>(c.parameters.at("POINT:RATE").Number()), 30.0f);
  EXPECT_FLOAT_EQ(static_cast<float>(c.parameters.at("POINT:SCALE").Number()), kC3dPointScale);
  EXPECT_EQ(c.parameters.at("POINT:UNITS").Strings(), std::vector<std::string>{"mm"});
  EXPECT_EQ(c.parameters.at("POINT:LABELS").Strings(), kLabels);
  EXPECT_EQ(c.parameters.at("POINT:LABELS").dims, (std::vector<int>{9, 3}));  // [width, count]
  EXPECT_EQ(c.parameters.at("POINT:FRAMES").Number(), 6);
  EXPECT_EQ(c.parameters.at("POINT:DATA_START").Number(), data_start);
  EXPECT_EQ(c.parameters.at("TRIAL:ACTUAL_END_FIELD").Number(0), 6);
  ASSERT_EQ(c.trajectories.frame_count(), 6);
  // Coordinates are floats in mm (the scale is not applied to float coordinates).
  EXPECT_NEAR(c.trajectories.frames[5][1].position_mm->z(), 655.25, 1e-4);
  EXPECT_NEAR(c.trajectories.frames[5][0].position_mm->x(), 0.625, 1e-5);
  // Residual = reprojection error in |scale| steps; camera mask = both cameras.
  EXPECT_NEAR(c.trajectories.frames[0][1].residual, 1.23, 1e-6);
  EXPECT_EQ(c.camera_masks[0][1], 3);
  // Carried: residual 0 (filled), position present; lost: a gap (residual -1.0 in the file).
  EXPECT_EQ(c.trajectories.frames[2][2].residual, 0.0);
  EXPECT_TRUE(c.trajectories.frames[2][2].position_mm);
  EXPECT_FALSE(c.trajectories.frames[4][2].position_mm);
  const size_t gap_word = 512 * (data_start - 1) + (4 * 3 + 2) * 16 + 12;
  EXPECT_FLOAT_EQ(FloatAt(b, gap_word), -1.0f);
  EXPECT_FLOAT_EQ(FloatAt(b, gap_word - 12), 0.0f);
  // Residuals saturate at 255 steps rather than wrapping into the camera mask.
  MarkerTrajectories big = t;
  big.frames[0][0].residual = 9.0;
  WriteC3d(Tmp("big.c3d"), big);
  EXPECT_NEAR(ReadC3d(Tmp("big.c3d")).trajectories.frames[0][0].residual, 2.55, 1e-6);
}

TEST(C3d, DegenerateAndBadInput) {
  MarkerTrajectories empty;
  empty.labels = {"a"};
  WriteC3d(Tmp("empty.c3d"), empty);  // zero frames is a valid (empty) trial
  EXPECT_EQ(ReadC3d(Tmp("empty.c3d")).trajectories.labels, std::vector<std::string>{"a"});
  MarkerTrajectories bad = empty;
  bad.labels.clear();
  EXPECT_THROW(WriteC3d(Tmp("bad.c3d"), bad), Error);
  bad = empty;
  bad.labels = {"a", "a"};
  EXPECT_THROW(WriteC3d(Tmp("bad.c3d"), bad), Error);
  bad = empty;
  bad.frames.push_back({});
  EXPECT_THROW(WriteC3d(Tmp("bad.c3d"), bad), Error);
  bad = empty;
  bad.labels.resize(256);
  for (int i = 0; i < 256; ++i) bad.labels[i] = "m" + std::to_string(i);
  EXPECT_THROW(WriteC3d(Tmp("bad.c3d"), bad), Error);
  std::ofstream(Tmp("not.c3d"), std::ios::binary) << std::string(2048, 'x');
  EXPECT_THROW(ReadC3d(Tmp("not.c3d")), Error);
  EXPECT_THROW(ReadC3d(Tmp("missing.c3d")), Error);
}

TEST(Trc, OpenSimLayoutWithGapsAsEmptyFields) {
  const MarkerTrajectories t = TrajectoriesFromTrackedFrames(kLabels, Frames(), 30.0);
  const std::string path = Tmp("markers.trc");
  WriteTrc(path, t);
  std::ifstream in(path);
  std::vector<std::string> lines;
  for (std::string l; std::getline(in, l);) lines.push_back(l);
  ASSERT_EQ(lines.size(), 6u + 6u);
  EXPECT_EQ(lines[0], "PathFileType\t4\t(X/Y/Z)\tmarkers.trc");
  EXPECT_EQ(lines[2], "30\t30\t6\t3\tmm\t30\t1\t6");
  EXPECT_EQ(lines[3], "Frame#\tTime\tforehead\t\t\tnose_base\t\t\tchin\t\t");
  EXPECT_EQ(lines[4], "\t\tX1\tY1\tZ1\tX2\tY2\tZ2\tX3\tY3\tZ3");
  EXPECT_TRUE(lines[5].empty());
  auto fields = [](const std::string& l) {
    std::vector<std::string> f;
    std::stringstream ss(l);
    for (std::string x; std::getline(ss, x, '\t');) f.push_back(x);
    if (!l.empty() && l.back() == '\t') f.push_back("");
    return f;
  };
  const auto row5 = fields(lines[6 + 5]);
  ASSERT_EQ(row5.size(), 11u);
  EXPECT_EQ(row5[0], "6");
  EXPECT_NEAR(std::stod(row5[1]), 5 / 30.0, 1e-6);
  EXPECT_NEAR(std::stod(row5[7]), 655.25, 1e-5);
  const auto gap = fields(lines[6 + 4]);
  ASSERT_EQ(gap.size(), 11u);
  EXPECT_TRUE(gap[8].empty() && gap[9].empty() && gap[10].empty());
  MarkerTrajectories bad = t;
  bad.labels[0] = "a\tb";
  EXPECT_THROW(WriteTrc(Tmp("bad.trc"), bad), Error);
  bad = t;
  bad.rate_hz = 0;
  EXPECT_THROW(WriteTrc(Tmp("bad.trc"), bad), Error);
}

TEST(Trajectories, FromTrackedFramesInTheHeadFrame) {
  const MarkerTrajectories head = TrajectoriesFromTrackedFrames(kLabels, Frames(), 30.0, TrajectoryFrame::kHead);
  EXPECT_NEAR(head.frames[3][2].position_mm->z(), 6.03, 1e-12);
  EXPECT_FALSE(head.frames[4][2].position_mm);
  EXPECT_THROW(TrajectoriesFromTrackedFrames({"a"}, Frames(), 30.0), Error);
}

}  // namespace
}  // namespace facecap
