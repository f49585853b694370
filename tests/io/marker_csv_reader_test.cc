// The marker CSV reader refuses what would make a take silently wrong (issue 15): NaN and infinite
// values, repeated (frame, marker) rows, frames that are not whole numbers; each names its line.
// The writer's commit is atomic: a run that fails leaves the previous file.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "facecap/core/error.h"
#include "facecap/core/file_io.h"
#include "facecap/io/marker_csv.h"
#include "test_util.h"

namespace facecap {
namespace {

const char* kHeader =
    "frame,time_s,marker,x_mm,y_mm,z_mm,status,head_x_mm,head_y_mm,head_z_mm,div_x_mm,div_y_mm,div_z_mm,"
    "reproj_px,left_x_px,left_y_px,right_x_px,right_y_px\n";

std::string Row(int frame, const std::string& marker, const std::string& x = "1.0") {
  return std::to_string(frame) + "," + std::to_string(frame / 30.0) + "," + marker + "," + x +
         ",2,600,tracked,1,2,3,0.1,0.2,0.3,0.5,100,200,90,200\n";
}

std::string ErrorOf(const std::string& text) {
  const std::string path = testing::ScratchDir("marker_csv_reader") + "/m.csv";
  testing::WriteText(path, text);
  try {
    ReadMarkerCsv(path);
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST(ReadMarkerCsv, ReadsAGoodFile) {
  const std::string path = testing::ScratchDir("marker_csv_reader_good") + "/m.csv";
  testing::WriteText(path, std::string(kHeader) + Row(0, "chin") + Row(0, "nose") + Row(1, "chin") +
                               "1,0.0333,nose,,,,lost,,,,,,,,,,,\n");
  const auto rows = ReadMarkerCsv(path);
  ASSERT_EQ(rows.size(), 4u);
  EXPECT_EQ(rows[2].frame, 1);
  EXPECT_DOUBLE_EQ(rows[2].point_in_left_mm->z(), 600.0);
  EXPECT_FALSE(rows[3].point_in_left_mm.has_value());
  EXPECT_EQ(rows[3].status, "lost");
}

TEST(ReadMarkerCsv, NanAndInfinityNameTheLine) {
  const std::string nan = ErrorOf(std::string(kHeader) + Row(0, "chin") + Row(1, "chin", "nan"));
  EXPECT_NE(nan.find("m.csv: line 3, column 4: 'nan' is not a finite number"), std::string::npos) << nan;
  const std::string inf = ErrorOf(std::string(kHeader) + Row(0, "chin", "-inf"));
  EXPECT_NE(inf.find("line 2, column 4: '-inf'"), std::string::npos) << inf;
  const std::string big = ErrorOf(std::string(kHeader) + Row(0, "chin", "1e400"));
  EXPECT_NE(big.find("line 2, column 4"), std::string::npos) << big;
}

TEST(ReadMarkerCsv, RepeatedRowsNameBothLines) {
  // The case: a conflicting duplicate changed the curves by 1.0 without a word.
  const std::string dup = ErrorOf(std::string(kHeader) + Row(0, "chin") + Row(0, "nose") + Row(0, "chin", "2.0"));
  EXPECT_NE(dup.find("m.csv: line 4: frame 0, marker 'chin' repeats line 2"), std::string::npos) << dup;
  EXPECT_EQ(ErrorOf(std::string(kHeader) + Row(0, "chin") + Row(1, "chin")), "");  // another frame: fine
}

TEST(ReadMarkerCsv, FramesMustBeWholeNumbers) {
  // A frame of 1e30 was undefined behaviour (a cast to int64).
  const std::string huge = ErrorOf(std::string(kHeader) + "1e30,0,chin,1,2,3,tracked\n");
  EXPECT_NE(huge.find("line 2, column 1: frame '1e30' is not a whole number >= 0"), std::string::npos) << huge;
  EXPECT_NE(ErrorOf(std::string(kHeader) + "2.5,0,chin,1,2,3,tracked\n").find("not a whole number"), std::string::npos);
  EXPECT_NE(ErrorOf(std::string(kHeader) + "-1,0,chin,1,2,3,tracked\n").find("not a whole number"), std::string::npos);
  EXPECT_NE(ErrorOf(std::string(kHeader) + "0,nan,chin,1,2,3,tracked\n").find("column 2"), std::string::npos);
  EXPECT_NE(ErrorOf("").find("empty file"), std::string::npos);
  EXPECT_NE(ErrorOf("frame,time_s\n").find("column 3 must be 'marker'"), std::string::npos);
}

TEST(MarkerCsvWriter, AFailedRunLeavesThePreviousFile) {
  const std::string dir = testing::ScratchDir("marker_csv_writer_atomic");
  const std::string path = dir + "/m.csv";
  WriteFileAtomically(path, std::string(kHeader) + Row(0, "chin"));
  {
    MarkerCsvWriter csv(path, {"chin"});
    TrackedFrame f;
    f.index = 0;
    f.markers.resize(1);
    csv.Write(f);
    // The run fails here (a truncated PNG at frame 10): the writer is destroyed without Close().
  }
  ASSERT_EQ(ReadMarkerCsv(path).size(), 1u);
  EXPECT_DOUBLE_EQ(ReadMarkerCsv(path)[0].point_in_left_mm->x(), 1.0);
  EXPECT_EQ(std::distance(std::filesystem::directory_iterator(dir), {}), 1);
  {
    MarkerCsvWriter csv(path, {"chin"});
    TrackedFrame f;
    f.markers.resize(1);
    csv.Write(f);
    csv.Close();
  }
  ASSERT_EQ(ReadMarkerCsv(path).size(), 1u);
  EXPECT_EQ(ReadMarkerCsv(path)[0].status, "lost");
}

}  // namespace
}  // namespace facecap
