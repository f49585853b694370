// The marker CSV's appended columns (issues 11, 13): the raw triangulation beside the filtered
// position, the frame's head pose, and how many views measured each marker; the first 18 columns and their reader are
// unchanged.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <fstream>
#include <sstream>

#include "facecap/core/error.h"
#include "facecap/io/marker_csv.h"

namespace facecap {
namespace {

std::vector<std::string> Fields(const std::string& line) {
  std::vector<std::string> out;
  std::stringstream ss(line);
  std::string f;
  while (std::getline(ss, f, ',')) out.push_back(f);
  if (!line.empty() && line.back() == ',') out.push_back("");
  return out;
}

TEST(MarkerCsvColumns, RawAndHeadPoseBesideTheFiltered) {
  const std::string path = std::string(FACECAP_TEST_TMP) + "/marker_csv_columns.csv";
  TrackedFrame f;
  f.index = 7;
  f.time_s = 0.25;
  f.template_initialised = true;
  Rigid3d head;
  head.R = Eigen::AngleAxisd(0.3, Eigen::Vector3d(0, 1, 0)).toRotationMatrix();
  head.t_mm = Eigen::Vector3d(1.5, -2.25, 650);
  f.camera_from_head = head;
  TrackedMarker tracked, carried;
  tracked.status = MarkerStatus::kTracked;
  tracked.point_in_left_mm = Eigen::Vector3d(10, 20, 600);
  tracked.raw_point_in_left_mm = Eigen::Vector3d(10.5, 19.5, 601);
  carried.status = MarkerStatus::kCarried;
  carried.point_in_left_mm = Eigen::Vector3d(1, 2, 3);
  carried.raw_point_in_left_mm = Eigen::Vector3d(9, 9, 9);  // stale: not written for a carried row
  f.markers = {tracked, carried};
  {
    MarkerCsvWriter w(path, {"a", "b"});
    w.Write(f);
    TrackedFrame no_head = f;
    no_head.camera_from_head.reset();
    no_head.index = 8;
    w.Write(no_head);
    w.Close();
  }
  std::ifstream in(path);
  std::string header, row_a, row_b, row_c;
  std::getline(in, header);
  std::getline(in, row_a);
  std::getline(in, row_b);
  std::getline(in, row_c);
  const auto h = Fields(header);
  ASSERT_EQ(h.size(), MarkerCsvColumns().size());
  ASSERT_EQ(h.size(), 29u);
  EXPECT_EQ(h[6], "status");
  EXPECT_EQ(h[18], "raw_x_mm");
  EXPECT_EQ(h[21], "head_qw");
  EXPECT_EQ(h[27], "head_tz_mm");
  EXPECT_EQ(h[28], "views");
  const auto a = Fields(row_a), b = Fields(row_b), c = Fields(row_c);
  ASSERT_EQ(a.size(), 29u);
  ASSERT_EQ(b.size(), 29u);
  ASSERT_EQ(c.size(), 29u);
  EXPECT_DOUBLE_EQ(std::stod(a[3]), 10);     // filtered
  EXPECT_DOUBLE_EQ(std::stod(a[18]), 10.5);  // raw
  EXPECT_DOUBLE_EQ(std::stod(a[20]), 601);
  EXPECT_TRUE(b[18].empty());  // carried: no raw triangulation
  EXPECT_EQ(a[28], "2");       // triangulated from both views
  EXPECT_TRUE(b[28].empty());  // carried: measured by no view
  const Eigen::Quaterniond q(std::stod(a[21]), std::stod(a[22]), std::stod(a[23]), std::stod(a[24]));
  EXPECT_LT(RotationAngleBetween(q.toRotationMatrix(), head.R), 1e-6);
  EXPECT_DOUBLE_EQ(std::stod(a[25]), 1.5);
  EXPECT_DOUBLE_EQ(std::stod(a[26]), -2.25);
  EXPECT_EQ(a.begin() + 21 == a.end() ? "" : a[21], b[21]);  // the same pose on each row of a frame
  EXPECT_TRUE(c[21].empty() && c[27].empty());               // no head pose: empty fields
  // The reader still parses the file (first 18 columns).
  const auto rows = ReadMarkerCsv(path);
  ASSERT_EQ(rows.size(), 4u);
  EXPECT_NEAR(rows[0].point_in_left_mm->x(), 10, 1e-9);
}

// A marker measured from one view (TrackerOptions::single_view) says so in the "views" column.
TEST(MarkerCsvColumns, OneViewMeasurementsAreFlagged) {
  const std::string path = std::string(FACECAP_TEST_TMP) + "/marker_csv_views.csv";
  TrackedFrame f;
  f.template_initialised = true;
  TrackedMarker one, lost;
  one.status = MarkerStatus::kTracked;
  one.single_view = true;
  one.point_in_left_mm = one.raw_point_in_left_mm = Eigen::Vector3d(1, 2, 500);
  f.markers = {one, lost};
  {
    MarkerCsvWriter w(path, {"a", "b"});
    w.Write(f);
    w.Close();
  }
  std::ifstream in(path);
  std::string header, row_a, row_b;
  std::getline(in, header);
  std::getline(in, row_a);
  std::getline(in, row_b);
  const auto a = Fields(row_a), b = Fields(row_b);
  ASSERT_EQ(a.size(), 29u);
  ASSERT_EQ(b.size(), 29u);
  EXPECT_EQ(a[28], "1");
  EXPECT_TRUE(b[28].empty());
  EXPECT_EQ(ReadMarkerCsv(path).size(), 2u);
}

// The row kept in memory is the row the file reads back: a lost marker without positions, a
// reprojection error only for a tracked one; a marker outside the frame is refused.
TEST(MarkerCsvColumns, TheRowInMemoryIsTheRowReadBack) {
  const std::string path = std::string(FACECAP_TEST_TMP) + "/marker_csv_row_of.csv";
  TrackedFrame f;
  f.index = 3;
  f.time_s = 0.1;
  TrackedMarker tracked, carried, lost;
  tracked.status = MarkerStatus::kTracked;
  tracked.point_in_left_mm = Eigen::Vector3d(10, 20, 600);
  tracked.point_in_head_mm = Eigen::Vector3d(1, 2, 3);
  tracked.divergence_mm = Eigen::Vector3d(0.5, 0, 0);
  tracked.reprojection_error_px = 0.25;
  tracked.left_px = Eigen::Vector2d(100.5, 200.25);
  carried = tracked;
  carried.status = MarkerStatus::kCarried;
  lost = tracked;
  lost.status = MarkerStatus::kLost;
  f.markers = {tracked, carried, lost};
  const std::vector<std::string> labels = {"a", "b", "c"};
  {
    MarkerCsvWriter w(path, labels);
    w.Write(f);
    w.Close();
  }
  const std::vector<MarkerCsvRow> read = ReadMarkerCsv(path);
  ASSERT_EQ(read.size(), 3u);
  for (size_t i = 0; i < 3; ++i) {
    const MarkerCsvRow r = MarkerCsvRowOf(f, i, labels[i]);
    EXPECT_EQ(r.frame, read[i].frame);
    EXPECT_EQ(r.marker, read[i].marker);
    EXPECT_EQ(r.status, read[i].status);
    EXPECT_EQ(r.point_in_left_mm.has_value(), read[i].point_in_left_mm.has_value()) << i;
    EXPECT_EQ(r.point_in_head_mm.has_value(), read[i].point_in_head_mm.has_value()) << i;
    EXPECT_EQ(r.divergence_mm.has_value(), read[i].divergence_mm.has_value()) << i;
    EXPECT_EQ(r.reprojection_error_px.has_value(), read[i].reprojection_error_px.has_value()) << i;
    EXPECT_EQ(r.left_px.has_value(), read[i].left_px.has_value()) << i;
    if (r.point_in_head_mm) {
      EXPECT_LT((*r.point_in_head_mm - *read[i].point_in_head_mm).norm(), 1e-4);
    }
  }
  EXPECT_FALSE(MarkerCsvRowOf(f, 2, "c").point_in_head_mm.has_value());
  EXPECT_FALSE(MarkerCsvRowOf(f, 1, "b").reprojection_error_px.has_value());
  EXPECT_THROW(MarkerCsvRowOf(f, 3, "d"), Error);
}

}  // namespace
}  // namespace facecap
