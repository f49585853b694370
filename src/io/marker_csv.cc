#include "facecap/io/marker_csv.h"

#include <Eigen/Geometry>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <sstream>

#include "facecap/core/error.h"

namespace facecap {
namespace {

std::string Num(double v, const char* fmt = "%.4f") {
  char buf[64];
  std::snprintf(buf, sizeof buf, fmt, v);
  return buf;
}

void Vec(std::string* line, const std::optional<Eigen::Vector3d>& v) {
  for (int k = 0; k < 3; ++k) *line += "," + (v ? Num((*v)[k]) : std::string());
}

std::vector<std::string> Split(const std::string& line) {
  std::vector<std::string> out;
  std::string cur;
  for (char c : line) {
    if (c == ',')
      out.push_back(cur), cur.clear();
    else if (c != '\r')
      cur += c;
  }
  out.push_back(cur);
  return out;
}

}  // namespace

const std::vector<std::string>& MarkerCsvColumns() {
  static const std::vector<std::string> columns = {
      "frame", "time_s", "marker", "x_mm", "y_mm", "z_mm", "status", "head_x_mm", "head_y_mm", "head_z_mm", "div_x_mm",
      "div_y_mm", "div_z_mm", "reproj_px", "left_x_px", "left_y_px", "right_x_px", "right_y_px",
      // Appended (issue 11, 13): the raw triangulation beside the filtered x/y/z, and the head pose
      // camera_from_head of the frame (unit quaternion w x y z, translation in mm).
      "raw_x_mm", "raw_y_mm", "raw_z_mm", "head_qw", "head_qx", "head_qy", "head_qz", "head_tx_mm", "head_ty_mm",
      "head_tz_mm",
      // Appended (issue 11, session 6): how many views measured a tracked marker (2: triangulated;
      // 1: on one view's ray at the 3D prediction's depth, TrackerOptions::single_view); empty otherwise.
      "views"};
  return columns;
}

MarkerCsvWriter::MarkerCsvWriter(const std::string& path, std::vector<std::string> labels)
    : path_(path), labels_(std::move(labels)) {
  if (labels_.empty()) throw Error(path_ + ": no marker labels");
  for (const auto& l : labels_)
    if (l.empty() || l.find_first_of(",\"\n\r") != std::string::npos)
      throw Error(path_ + ": marker label '" + l + "' is empty or holds a comma, quote or newline");
  out_ = AtomicFileWriter(path_);
  const auto& cols = MarkerCsvColumns();
  std::string header;
  for (size_t i = 0; i < cols.size(); ++i) header += (i ? "," : "") + cols[i];
  out_.Write(header + "\n");
}

void MarkerCsvWriter::Write(const TrackedFrame& f) {
  if (f.markers.size() != labels_.size())
    throw Error(path_ + ": frame " + std::to_string(f.index) + " has " + std::to_string(f.markers.size()) +
                " markers, expected " + std::to_string(labels_.size()));
  std::string head;  // the frame's head pose, the same on each of its rows
  if (f.camera_from_head) {
    const Eigen::Quaterniond q(f.camera_from_head->R);
    for (double v : {q.w(), q.x(), q.y(), q.z()}) head += "," + Num(v, "%.7f");
    for (int k = 0; k < 3; ++k) head += "," + Num(f.camera_from_head->t_mm[k]);
  } else {
    head = ",,,,,,,";
  }
  for (size_t i = 0; i < labels_.size(); ++i) {
    const MarkerCsvRow r = MarkerCsvRowOf(f, i, labels_[i]);
    const TrackedMarker& m = f.markers[i];
    std::string line = std::to_string(r.frame) + "," + Num(r.time_s, "%.6f") + "," + r.marker;
    Vec(&line, r.point_in_left_mm);
    line += "," + r.status;
    Vec(&line, r.point_in_head_mm);
    Vec(&line, r.divergence_mm);
    line += "," + (r.reprojection_error_px ? Num(*r.reprojection_error_px) : std::string());
    for (const auto* px : {&r.left_px, &r.right_px})
      for (int k = 0; k < 2; ++k) line += "," + (*px ? Num((**px)[k], "%.3f") : std::string());
    Vec(&line, m.status == MarkerStatus::kTracked ? m.raw_point_in_left_mm : std::nullopt);
    line += head;
    line += "," + (m.status == MarkerStatus::kTracked ? std::string(m.single_view ? "1" : "2") : std::string());
    out_.Write(line + "\n");
  }
}

void MarkerCsvWriter::Close() { out_.Commit(); }

std::vector<MarkerCsvRow> ReadMarkerCsv(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw Error(path + ": cannot open marker CSV");
  std::string line;
  if (!std::getline(in, line)) throw Error(path + ": empty file");
  const auto header = Split(line);
  const auto& cols = MarkerCsvColumns();
  for (size_t i = 0; i < 7; ++i)
    if (i >= header.size() || header[i] != cols[i])
      throw Error(path + ": line 1: column " + std::to_string(i + 1) + " must be '" + cols[i] + "'");
  std::vector<MarkerCsvRow> rows;
  std::map<std::pair<int64_t, std::string>, int> first_line_of;
  int line_no = 1;
  while (std::getline(in, line)) {
    ++line_no;
    if (line.empty()) continue;
    const auto f = Split(line);
    auto where = [&](size_t c) {
      return path + ": line " + std::to_string(line_no) + ", column " + std::to_string(c + 1);
    };
    if (f.size() < 7) throw Error(where(f.size()) + ": too few fields");
    auto num = [&](size_t c) -> std::optional<double> {
      if (c >= f.size() || f[c].empty()) return std::nullopt;
      try {
        size_t used = 0;
        const double v = std::stod(f[c], &used);
        if (used != f[c].size()) throw std::invalid_argument("trailing");
        if (!std::isfinite(v)) throw std::out_of_range("not finite");
        return v;
      } catch (const std::exception&) {
        // NaN and infinity are refused here, naming the line, rather than dropping the marker later.
        throw Error(where(c) + ": '" + f[c] + "' is not a finite number");
      }
    };
    auto vec3 = [&](size_t c) -> std::optional<Eigen::Vector3d> {
      const auto x = num(c), y = num(c + 1), z = num(c + 2);
      if (!x || !y || !z) return std::nullopt;
      return Eigen::Vector3d(*x, *y, *z);
    };
    MarkerCsvRow r;
    const auto frame = num(0), time = num(1);
    if (!frame || !time) throw Error(where(0) + ": frame and time_s are required");
    // Whole frame numbers in [0, 2^53] only (a cast of 1e30 to int64 is undefined behaviour).
    if (!(*frame >= 0 && *frame <= 9007199254740992.0) || std::floor(*frame) != *frame)
      throw Error(where(0) + ": frame '" + f[0] + "' is not a whole number >= 0");
    r.frame = static_cast<int64_t>(*frame);
    r.time_s = *time;
    r.marker = f[2];
    r.point_in_left_mm = vec3(3);
    r.status = f[6];
    if (r.status != "tracked" && r.status != "carried" && r.status != "lost")
      throw Error(where(6) + ": status '" + r.status + "' is not tracked, carried or lost");
    r.point_in_head_mm = vec3(7);
    r.divergence_mm = vec3(10);
    r.reprojection_error_px = num(13);
    if (auto x = num(14), y = num(15); x && y) r.left_px = Eigen::Vector2d(*x, *y);
    if (auto x = num(16), y = num(17); x && y) r.right_px = Eigen::Vector2d(*x, *y);
    // One row per marker per frame: a repeated (frame, marker) would silently override the first.
    const auto [it, inserted] = first_line_of.emplace(std::make_pair(r.frame, r.marker), line_no);
    if (!inserted)
      throw Error(path + ": line " + std::to_string(line_no) + ": frame " + std::to_string(r.frame) + ", marker '" +
                  r.marker + "' repeats line " + std::to_string(it->second));
    rows.push_back(r);
  }
  if (in.bad()) throw Error(path + ": read failed after line " + std::to_string(line_no));
  return rows;
}

MarkerCsvRow MarkerCsvRowOf(const TrackedFrame& f, size_t i, const std::string& label) {
  if (i >= f.markers.size())
    throw Error("frame " + std::to_string(f.index) + ": marker " + std::to_string(i) + " of " +
                std::to_string(f.markers.size()));
  const TrackedMarker& m = f.markers[i];
  const bool lost = m.status == MarkerStatus::kLost;
  MarkerCsvRow r;
  r.frame = f.index;
  r.time_s = f.time_s;
  r.marker = label;
  r.status = MarkerStatusName(m.status);
  if (!lost) {
    r.point_in_left_mm = m.point_in_left_mm;
    r.point_in_head_mm = m.point_in_head_mm;
    r.divergence_mm = m.divergence_mm;
  }
  if (m.status == MarkerStatus::kTracked) r.reprojection_error_px = m.reprojection_error_px;
  r.left_px = m.left_px;
  r.right_px = m.right_px;
  return r;
}

}  // namespace facecap
