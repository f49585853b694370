#include "facecap/io/contraction_csv.h"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>


#include "facecap/core/error.h"
#include "facecap/core/file_io.h"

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

}  // namespace

void WriteContractionCsv(const ContractionCurves& c, const std::string& path) {
  if (c.dof_names.empty()) throw Error(path + ": no contraction curves to write (no DOF names)");
  for (size_t d = 0; d < c.dof_names.size(); ++d)
    if (c.dof_names[d].empty() || c.dof_names[d].find_first_of(",\n\"") != std::string::npos)
      throw Error(path + ": DOF name " + std::to_string(d) + " ('" + c.dof_names[d] +
                  "') is empty or holds a comma, quote or newline");
  if (c.times_s.size() != c.values.size())
    throw Error(path + ": " + std::to_string(c.times_s.size()) + " times but " +
                std::to_string(c.values.size()) + " rows of values");
  std::ostringstream out;
  out << "time_s";
  for (const auto& n : c.dof_names) out << ',' << n;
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
  if (header.size() < 2 || Trim(header[0]) != "time_s")
    throw Error(path + ":1: expected a header 'time_s,<dof>,...'");
  for (size_t k = 1; k < header.size(); ++k) c.dof_names.push_back(Trim(header[k]));
  int line_no = 1;
  while (std::getline(in, line)) {
    ++line_no;
    line = Trim(line);
    if (line.empty()) continue;
    const auto cells = SplitCommas(line);
    if (cells.size() != header.size())
      throw Error(path + ":" + std::to_string(line_no) + ": " + std::to_string(cells.size()) +
                  " columns, the header has " + std::to_string(header.size()));
    std::vector<double> row;
    for (size_t k = 0; k < cells.size(); ++k) {
      const std::string cell = Trim(cells[k]);
      char* end = nullptr;
      const double v = std::strtod(cell.c_str(), &end);
      if (cell.empty() || *end != '\0' || !std::isfinite(v))
        throw Error(path + ":" + std::to_string(line_no) + ": column '" + Trim(header[k]) +
                    "' is not a number ('" + cell + "')");
      if (k == 0) c.times_s.push_back(v);
      else row.push_back(v);
    }
    c.values.push_back(row);
  }
  return c;
}

}  // namespace facecap::io
