// Muscle contraction curves as CSV: a header `time_s,<dof 1>,...,<dof N>` (the muscle names and the
// jaw), then one row per frame. Spreadsheets and plotting tools read it directly.
#pragma once

#include <string>
#include <vector>

namespace facecap::io {

// Contraction values over time: values[f][d] is DOF d (a muscle contraction in [0, 1], or the jaw
// rotation in its own units, named in dof_names) at times_s[f].
struct ContractionCurves {
  std::vector<std::string> dof_names;
  std::vector<double> times_s;
  std::vector<std::vector<double>> values;
};

// Writes the curves atomically (temporary file, then rename). Throws facecap::Error for an empty
// or comma-containing name, a row whose length differs from the names, non-increasing times, a NaN,
// or a file that cannot be written.
void WriteContractionCsv(const ContractionCurves& curves, const std::string& path);

// Reads what WriteContractionCsv wrote. Throws facecap::Error naming the file and line for a
// missing header, a bad number, or a row with the wrong number of columns.
ContractionCurves ReadContractionCsv(const std::string& path);

}  // namespace facecap::io
