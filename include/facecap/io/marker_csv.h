// The tracker's per-frame, per-marker CSV (issue 6). One row per marker per frame, columns:
//   frame,time_s,marker,x_mm,y_mm,z_mm,status,            (3D in the left camera frame)
//   head_x_mm,head_y_mm,head_z_mm,div_x_mm,div_y_mm,div_z_mm,reproj_px,
//   left_x_px,left_y_px,right_x_px,right_y_px,
//   raw_x_mm,raw_y_mm,raw_z_mm,                   (the triangulation before the filter; tracked only)
//   head_qw,head_qx,head_qy,head_qz,head_tx_mm,head_ty_mm,head_tz_mm  (camera_from_head of the frame)
// status is tracked|carried|lost; missing values are empty fields; numbers use '.' decimals.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "facecap/core/file_io.h"
#include "facecap/tracking/marker_tracker.h"

namespace facecap {

const std::vector<std::string>& MarkerCsvColumns();

// Streams tracked frames to a CSV file as they are produced, atomically: the file appears (or
// replaces an older one) only at Close(); a writer destroyed before (a failed run) leaves the old file.
class MarkerCsvWriter {
 public:
  // Opens `path` and writes the header. Throws facecap::Error if it cannot be opened or the
  // labels are empty or contain commas, quotes or newlines.
  MarkerCsvWriter(const std::string& path, std::vector<std::string> labels);
  // Throws facecap::Error when the frame's marker count differs from the labels', or on I/O failure.
  void Write(const TrackedFrame& frame);
  void Close();  // commits the file; throws facecap::Error on failure (the old file then stays)

 private:
  std::string path_;
  std::vector<std::string> labels_;
  AtomicFileWriter out_;
};

// One parsed row (for tests and importers).
struct MarkerCsvRow {
  int64_t frame = 0;
  double time_s = 0;
  std::string marker;
  std::optional<Eigen::Vector3d> point_in_left_mm;
  std::string status;
  std::optional<Eigen::Vector3d> point_in_head_mm, divergence_mm;
  std::optional<double> reprojection_error_px;
  std::optional<Eigen::Vector2d> left_px, right_px;
};

// Reads a marker CSV; the first seven columns must be the issue's. Throws facecap::Error naming
// the line and column of a malformed value (a non-number, NaN or infinity, a frame that is not a
// whole number >= 0), and the lines of a repeated (frame, marker) row.
std::vector<MarkerCsvRow> ReadMarkerCsv(const std::string& path);

// The row MarkerCsvWriter writes for `frame`'s marker `marker` under `label`, as ReadMarkerCsv
// reads it back (before the CSV's rounding): a lost marker has no positions, only a tracked one a
// reprojection error. So a take kept in memory goes where a CSV would. Throws facecap::Error for a
// marker index outside the frame.
MarkerCsvRow MarkerCsvRowOf(const TrackedFrame& frame, size_t marker, const std::string& label);

}  // namespace facecap
