#include "facecap/core/planar_target.h"
#include "facecap/core/assets.h"

#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "facecap/core/error.h"
#include "facecap/core/json_file.h"

namespace facecap {
namespace {

bool ParseIntStrict(const std::string& s, int* out) {
  if (s.empty()) return false;
  size_t used = 0;
  try {
    const int v = std::stoi(s, &used);
    if (used != s.size()) return false;
    *out = v;
    return true;
  } catch (...) {
    return false;
  }
}

bool ParseDoubleStrict(const std::string& s, double* out) {
  if (s.empty()) return false;
  size_t used = 0;
  try {
    const double v = std::stod(s, &used);
    if (used != s.size() || !std::isfinite(v)) return false;
    *out = v;
    return true;
  } catch (...) {
    return false;
  }
}

std::vector<std::string> Split(const std::string& s, char sep) {
  std::vector<std::string> parts;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, sep)) parts.push_back(item);
  if (!s.empty() && s.back() == sep) parts.push_back("");
  return parts;
}

// "NXxNY:SIZE" after the kind name; throws naming the bad part.
void ParseGridSpec(const std::string& spec, const std::vector<std::string>& parts, int* nx, int* ny, double* size_mm) {
  if (parts.size() != 3)
    throw Error("target spec '" + spec + "': expected KIND:NXxNY:SIZE_MM (e.g. chessboard:9x6:25)");
  const auto dims = Split(parts[1], 'x');
  if (dims.size() != 2 || !ParseIntStrict(dims[0], nx) || !ParseIntStrict(dims[1], ny))
    throw Error("target spec '" + spec + "': grid size '" + parts[1] + "' is not NXxNY");
  if (!ParseDoubleStrict(parts[2], size_mm) || *size_mm <= 0)
    throw Error("target spec '" + spec + "': size '" + parts[2] + "' is not a positive number (mm)");
}

}  // namespace

PlanarTarget MakeChessboard(int cols, int rows, double square_mm) {
  if (cols < 2 || rows < 2 || cols > 100 || rows > 100)
    throw Error("chessboard: need 2..100 inner corners each way, got " + std::to_string(cols) + "x" +
                std::to_string(rows));
  if (!(square_mm > 0) || !std::isfinite(square_mm)) throw Error("chessboard: square size must be positive (mm)");
  PlanarTarget t;
  t.kind = TargetKind::kChessboard;
  std::ostringstream spec;
  spec << "chessboard:" << cols << "x" << rows << ":" << square_mm;
  t.spec = spec.str();
  t.cols = cols;
  t.rows = rows;
  t.pitch_mm = square_mm;
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < cols; ++c) t.points_mm.emplace_back(c * square_mm, r * square_mm, 0.0);
  // Squares span [-1, cols] x [-1, rows] in units of square_mm; one white square of margin.
  const double margin = square_mm;
  t.sheet_origin_mm = Eigen::Vector2d(-square_mm - margin, -square_mm - margin);
  t.width_mm = (cols + 1) * square_mm + 2 * margin;
  t.height_mm = (rows + 1) * square_mm + 2 * margin;
  return t;
}

PlanarTarget MakeAsymmetricCircles(int cols, int rows, double pitch_mm) {
  if (cols < 2 || rows < 3 || cols > 100 || rows > 100)
    throw Error("acircles: need >= 2 columns and >= 3 rows, got " + std::to_string(cols) + "x" + std::to_string(rows));
  if (!(pitch_mm > 0) || !std::isfinite(pitch_mm)) throw Error("acircles: pitch must be positive (mm)");
  PlanarTarget t;
  t.kind = TargetKind::kAsymmetricCircles;
  std::ostringstream spec;
  spec << "acircles:" << cols << "x" << rows << ":" << pitch_mm;
  t.spec = spec.str();
  t.cols = cols;
  t.rows = rows;
  t.pitch_mm = pitch_mm;
  t.circle_radius_mm = 0.3 * pitch_mm;
  for (int i = 0; i < rows; ++i)
    for (int j = 0; j < cols; ++j) {
      t.points_mm.emplace_back((2 * j + i % 2) * pitch_mm, i * pitch_mm, 0.0);
      t.radii_mm.push_back(t.circle_radius_mm);
    }
  const double margin = 1.5 * pitch_mm;
  t.sheet_origin_mm = Eigen::Vector2d(-margin, -margin);
  t.width_mm = (2 * (cols - 1) + 1) * pitch_mm + 2 * margin;
  t.height_mm = (rows - 1) * pitch_mm + 2 * margin;
  return t;
}

PlanarTarget LoadCircles30(const std::string& layout_json_path) {
  const std::string path = layout_json_path.empty() ? AssetPath("targets/circles30.json") : layout_json_path;
  const nlohmann::json j = ReadJsonFile(path, "circles30 target layout");
  auto number = [&](const char* key) {
    if (!j.contains(key) || !j[key].is_number()) throw Error(path + ": field '" + key + "' is missing or not a number");
    return j[key].get<double>();
  };
  const double cols_d = number("cols"), rows_d = number("rows");
  const double pitch = number("pitch_mm"), radius = number("radius_mm");
  const double mark_radius = number("mark_radius_mm"), margin = number("margin_mm");
  const int cols = static_cast<int>(cols_d), rows = static_cast<int>(rows_d);
  if (cols != cols_d || rows != rows_d || cols < 3 || rows < 3 || cols * rows != 30)
    throw Error(path + ": 'cols' x 'rows' must be whole numbers >= 3 giving 30 circles");
  if (!(pitch > 0) || !(radius > 0) || !(mark_radius > radius) || 2 * mark_radius >= pitch || margin < 0)
    throw Error(path + ": need 0 < radius_mm < mark_radius_mm < pitch_mm / 2 and margin_mm >= 0");
  if (!j.contains("marks") || !j["marks"].is_array())
    throw Error(path + ": field 'marks' is missing or not an array of [col, row]");
  PlanarTarget t;
  t.kind = TargetKind::kCircles30;
  t.spec = "circles30";
  t.cols = cols;
  t.rows = rows;
  t.pitch_mm = pitch;
  t.circle_radius_mm = radius;
  t.radii_mm.assign(30, radius);
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < cols; ++c) t.points_mm.emplace_back(c * pitch, r * pitch, 0.0);
  const auto& marks = j["marks"];
  for (size_t m = 0; m < marks.size(); ++m) {
    const auto& mk = marks[m];
    if (!mk.is_array() || mk.size() != 2 || !mk[0].is_number_integer() || !mk[1].is_number_integer())
      throw Error(path + ": marks[" + std::to_string(m) + "] is not [col, row]");
    const std::string at = path + ": marks[" + std::to_string(m) + "]";
    const int c = JsonInt(mk[0], at), r = JsonInt(mk[1], at);
    if (c < 0 || c >= cols || r < 0 || r >= rows)
      throw Error(path + ": marks[" + std::to_string(m) + "] lies outside the grid");
    t.radii_mm[r * cols + c] = mark_radius;
  }
  // The detector (src/calib/circles30_detector.cc) relies on this L of three marks.
  const bool l_shape = marks.size() == 3 && t.radii_mm[0] == mark_radius && t.radii_mm[1] == mark_radius &&
                       t.radii_mm[cols] == mark_radius;
  if (!l_shape) throw Error(path + ": 'marks' must be exactly [[0,0],[1,0],[0,1]]");
  t.sheet_origin_mm = Eigen::Vector2d(-mark_radius - margin, -mark_radius - margin);
  t.width_mm = (cols - 1) * pitch + 2 * (mark_radius + margin);
  t.height_mm = (rows - 1) * pitch + 2 * (mark_radius + margin);
  return t;
}

PlanarTarget ParseTargetSpec(const std::string& spec) {
  if (spec == "circles30") return LoadCircles30();
  const auto parts = Split(spec, ':');
  if (parts.empty()) throw Error("target spec is empty (chessboard:NXxNY:MM, acircles:NXxNY:MM, circles30)");
  int nx = 0, ny = 0;
  double size = 0;
  if (parts[0] == "chessboard") {
    ParseGridSpec(spec, parts, &nx, &ny, &size);
    return MakeChessboard(nx, ny, size);
  }
  if (parts[0] == "acircles") {
    ParseGridSpec(spec, parts, &nx, &ny, &size);
    return MakeAsymmetricCircles(nx, ny, size);
  }
  throw Error("target spec '" + spec + "': unknown kind '" + parts[0] +
              "' (chessboard:NXxNY:MM, acircles:NXxNY:MM, circles30)");
}

float PlanarTarget::IntensityAt(double x, double y) const {
  const double sx = x - sheet_origin_mm.x(), sy = y - sheet_origin_mm.y();
  if (!(sx >= 0 && sy >= 0 && sx <= width_mm && sy <= height_mm)) return -1.0f;
  switch (kind) {
    case TargetKind::kChessboard: {
      if (pitch_mm <= 0) return 1.0f;
      const double u = x / pitch_mm, v = y / pitch_mm;
      if (u < -1 || v < -1 || u >= cols || v >= rows) return 1.0f;
      const long iu = static_cast<long>(std::floor(u)), iv = static_cast<long>(std::floor(v));
      return ((iu + iv) & 1) == 0 ? 0.0f : 1.0f;
    }
    case TargetKind::kAsymmetricCircles: {
      if (pitch_mm <= 0) return 1.0f;
      const long i = std::lround(y / pitch_mm);
      if (i < 0 || i >= rows) return 1.0f;
      const long j = std::lround((x / pitch_mm - (i % 2)) / 2.0);
      if (j < 0 || j >= cols) return 1.0f;
      const double dx = x - (2 * j + i % 2) * pitch_mm, dy = y - i * pitch_mm;
      return dx * dx + dy * dy <= circle_radius_mm * circle_radius_mm ? 0.0f : 1.0f;
    }
    case TargetKind::kCircles30: {
      if (pitch_mm <= 0) return 1.0f;
      const long c = std::lround(x / pitch_mm), r = std::lround(y / pitch_mm);
      if (c < 0 || r < 0 || c >= cols || r >= rows) return 1.0f;
      const size_t idx = static_cast<size_t>(r * cols + c);
      const double rad = idx < radii_mm.size() ? radii_mm[idx] : circle_radius_mm;
      const double dx = x - c * pitch_mm, dy = y - r * pitch_mm;
      return dx * dx + dy * dy <= rad * rad ? 0.0f : 1.0f;
    }
  }
  return 1.0f;
}

}  // namespace facecap
