#include "facecap/io/contraction_csv.h"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "facecap/core/error.h"
#include "facecap/core/file_io.h"
#include "facecap/perform/arkit_channels.h"

namespace facecap::io {
namespace {

std::vector<std::string> SplitCommas(const std::string& line) {
  std::vector<std::string> out;
  std::string cell;
  std::istringstream in(line);
  while (std::getline(in, cell, ',')) out.push_back(cell);
  if (!line.empty() && line.back() == ',') out.emplace_back();
  return out;
}

std::string Trim(std::string s) {
  while (!s.empty() && (s.back() == '\r' || s.back() == ' ' || s.back() == '\t')) s.pop_back();
  size_t i = 0;
  while (i < s.size() && (s[i] == ' ' || s[i] == '\t')) ++i;
  return s.substr(i);
}

bool IsExtra(const std::string& name) { return name.rfind("arkit_", 0) == 0 || name.rfind("head_", 0) == 0; }

}  // namespace

std::vector<std::string> CurvesExtraColumns() {
  std::vector<std::string> names;
  for (const auto& n : perform::ArkitChannelNames()) names.push_back("arkit_" + n);
  for (const char* h : {"head_yaw_rad", "head_pitch_rad", "head_roll_rad", "head_qx", "head_qy", "head_qz", "head_qw",
                        "head_tx_mm", "head_ty_mm", "head_tz_mm", "head_tracked"})
    names.emplace_back(h);
  return names;
}

std::vector<double> CurvesExtraRow(const perform::ArkitValues& arkit, const perform::HeadSample& head) {
  std::vector<double> row(arkit.begin(), arkit.end());
  const Eigen::Quaterniond q = head.rotation;
  for (double v :
       {head.yaw_pitch_roll_rad.x(), head.yaw_pitch_roll_rad.y(), head.yaw_pitch_roll_rad.z(), q.x(), q.y(), q.z(),
        q.w(), head.translation_mm.x(), head.translation_mm.y(), head.translation_mm.z(), head.tracked ? 1.0 : 0.0})
    row.push_back(v);
  return row;
}

int FindExtraColumn(const ContractionCurves& curves, const std::string& name) {
  for (size_t i = 0; i < curves.extra_names.size(); ++i)
    if (curves.extra_names[i] == name) return static_cast<int>(i);
  return -1;
}

void WriteContractionCsv(const ContractionCurves& c, const std::string& path) {
  if (c.dof_names.empty()) throw Error(path + ": no contraction curves to write (no DOF names)");
  for (size_t d = 0; d < c.dof_names.size(); ++d)
    if (c.dof_names[d].empty() || c.dof_names[d].find_first_of(",\n\"") != std::string::npos)
      throw Error(path + ": DOF name " + std::to_string(d) + " ('" + c.dof_names[d] +
                  "') is empty or holds a comma, quote or newline");
  if (c.times_s.size() != c.values.size())
    throw Error(path + ": " + std::to_string(c.times_s.size()) + " times but " + std::to_string(c.values.size()) +
                " rows of values");
  for (size_t d = 0; d < c.extra_names.size(); ++d)
    if (!IsExtra(c.extra_names[d]) || c.extra_names[d].find_first_of(",\n\"") != std::string::npos)
      throw Error(path + ": extra column '" + c.extra_names[d] + "' must start with arkit_ or head_ and hold no comma");
  if (!c.extra_names.empty() && c.extra_values.size() != c.values.size())
    throw Error(path + ": " + std::to_string(c.extra_values.size()) + " rows of extra columns for " +
                std::to_string(c.values.size()) + " frames");
  std::ostringstream out;
  out << "time_s";
  for (const auto& n : c.dof_names) out << ',' << n;
  for (const auto& n : c.extra_names) out << ',' << n;
  out << '\n';
  char buf[64];
  for (size_t f = 0; f < c.values.size(); ++f) {
    if (c.values[f].size() != c.dof_names.size())
      throw Error(path + ": frame " + std::to_string(f) + " has " + std::to_string(c.values[f].size()) +
                  " values for " + std::to_string(c.dof_names.size()) + " DOFs");
    if (!std::isfinite(c.times_s[f]) || (f > 0 && !(c.times_s[f] > c.times_s[f - 1])))
      throw Error(path + ": frame " + std::to_string(f) + ": times must be finite and increasing");
    std::snprintf(buf, sizeof(buf), "%.6f", c.times_s[f]);
    out << buf;
    for (size_t d = 0; d < c.values[f].size(); ++d) {
      if (!std::isfinite(c.values[f][d]))
        throw Error(path + ": frame " + std::to_string(f) + " DOF '" + c.dof_names[d] + "' is NaN or infinite");
      std::snprintf(buf, sizeof(buf), ",%.9g", c.values[f][d]);
      out << buf;
    }
    if (!c.extra_names.empty()) {
      if (c.extra_values[f].size() != c.extra_names.size())
        throw Error(path + ": frame " + std::to_string(f) + " has " + std::to_string(c.extra_values[f].size()) +
                    " extra values for " + std::to_string(c.extra_names.size()) + " extra columns");
      for (size_t d = 0; d < c.extra_names.size(); ++d) {
        if (!std::isfinite(c.extra_values[f][d]))
          throw Error(path + ": frame " + std::to_string(f) + " column '" + c.extra_names[d] + "' is NaN or infinite");
        std::snprintf(buf, sizeof(buf), ",%.9g", c.extra_values[f][d]);
        out << buf;
      }
    }
    out << '\n';
  }
  WriteFileAtomically(path, out.str());
}

ContractionCurves ReadContractionCsv(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw Error(path + ": cannot open");
  ContractionCurves c;
  std::string line;
  if (!std::getline(in, line)) throw Error(path + ": the file is empty");
  auto header = SplitCommas(Trim(line));
  if (header.size() < 2 || Trim(header[0]) != "time_s") throw Error(path + ":1: expected a header 'time_s,<dof>,...'");
  std::vector<bool> extra(header.size(), false);
  for (size_t k = 1; k < header.size(); ++k) {
    const std::string name = Trim(header[k]);
    extra[k] = IsExtra(name);
    (extra[k] ? c.extra_names : c.dof_names).push_back(name);
  }
  int line_no = 1;
  while (std::getline(in, line)) {
    ++line_no;
    line = Trim(line);
    if (line.empty()) continue;
    const auto cells = SplitCommas(line);
    if (cells.size() != header.size())
      throw Error(path + ":" + std::to_string(line_no) + ": " + std::to_string(cells.size()) +
                  " columns, the header has " + std::to_string(header.size()));
    std::vector<double> row, extra_row;
    for (size_t k = 0; k < cells.size(); ++k) {
      const std::string cell = Trim(cells[k]);
      char* end = nullptr;
      const double v = std::strtod(cell.c_str(), &end);
      if (cell.empty() || *end != '\0' || !std::isfinite(v))
        throw Error(path + ":" + std::to_string(line_no) + ": column '" + Trim(header[k]) + "' is not a number ('" +
                    cell + "')");
      if (k == 0)
        c.times_s.push_back(v);
      else
        (extra[k] ? extra_row : row).push_back(v);
    }
    c.values.push_back(row);
    if (!c.extra_names.empty()) c.extra_values.push_back(extra_row);
  }
  return c;
}

}  // namespace facecap::io
