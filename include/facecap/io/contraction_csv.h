// Muscle contraction curves as CSV: a header `time_s,<dof 1>,...,<dof N>` (the muscle names and the
// jaw), then optional extra columns (the 52 ARKit channels as `arkit_<name>`, the head pose as
// `head_*`, see CurvesExtraColumns), then one row per frame. Spreadsheets and plotting tools read
// it directly.
#pragma once

#include <string>
#include <vector>

#include "facecap/perform/arkit_channels.h"
#include "facecap/perform/head_motion.h"

namespace facecap::io {

// Contraction values over time: values[f][d] is DOF d (a muscle contraction in [0, 1], or the jaw
// rotation in its own units, named in dof_names) at times_s[f].
struct ContractionCurves {
  std::vector<std::string> dof_names;
  std::vector<double> times_s;
  std::vector<std::vector<double>> values;
  // Columns after the DOFs (names starting "arkit_" or "head_"); extra_values[f] has one value per
  // name, or the whole vector is empty.
  std::vector<std::string> extra_names;
  std::vector<std::vector<double>> extra_values;
};

// The extra columns perform writes: arkit_<name> for the 52 ARKit channels (0..1), then
// head_yaw_rad, head_pitch_rad, head_roll_rad, head_qx, head_qy, head_qz, head_qw (world_from_mesh,
// perform/head_motion.h), head_tx_mm, head_ty_mm, head_tz_mm, head_tracked (1 measured, 0 held).
std::vector<std::string> CurvesExtraColumns();
// One row of those columns.
std::vector<double> CurvesExtraRow(const perform::ArkitValues& arkit, const perform::HeadSample& head);
// The index of a column in curves.extra_names, or -1.
int FindExtraColumn(const ContractionCurves& curves, const std::string& name);

// Writes the curves atomically (temporary file, then rename). Throws facecap::Error for an empty
// or comma-containing name, a row whose length differs from the names, non-increasing times, a NaN,
// or a file that cannot be written.
void WriteContractionCsv(const ContractionCurves& curves, const std::string& path);

// Reads what WriteContractionCsv wrote. Throws facecap::Error naming the file and line for a
// missing header, a bad number, or a row with the wrong number of columns. Columns named arkit_*
// or head_* go to extra_names / extra_values.
ContractionCurves ReadContractionCsv(const std::string& path);

}  // namespace facecap::io
