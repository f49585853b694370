#include "facecap/io/trc_writer.h"

#include <cstdio>
#include <filesystem>
#include <sstream>

#include "facecap/core/file_io.h"

#include "facecap/core/error.h"

namespace facecap {

void WriteTrc(const std::string& path, const MarkerTrajectories& t) {
  t.Validate(path);
  for (const auto& l : t.labels)
    if (l.find_first_of("\t\n\r") != std::string::npos)
      throw Error(path + ": marker label '" + l + "' holds a tab or newline");
  std::ostringstream out;
  const int n = static_cast<int>(t.labels.size());
  const int frames = t.frame_count();
  char buf[128];
  out << "PathFileType\t4\t(X/Y/Z)\t" << std::filesystem::path(path).filename().string() << "\n";
  out << "DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\tOrigDataRate\tOrigDataStartFrame\tOrigNumFrames\n";
  std::snprintf(buf, sizeof buf, "%.6g\t%.6g\t%d\t%d\tmm\t%.6g\t%lld\t%d\n", t.rate_hz, t.rate_hz, frames, n, t.rate_hz,
                static_cast<long long>(t.first_frame), frames);
  out << buf;
  out << "Frame#\tTime";
  for (const auto& l : t.labels) out << "\t" << l << "\t\t";
  out << "\n\t";
  for (int m = 1; m <= n; ++m) out << "\tX" << m << "\tY" << m << "\tZ" << m;
  out << "\n\n";
  for (int f = 0; f < frames; ++f) {
    std::snprintf(buf, sizeof buf, "%lld\t%.6f", static_cast<long long>(t.first_frame) + f, f / t.rate_hz);
    out << buf;
    for (const auto& s : t.frames[f]) {
      if (!s.position_mm) {
        out << "\t\t\t";
        continue;
      }
      std::snprintf(buf, sizeof buf, "\t%.5f\t%.5f\t%.5f", s.position_mm->x(), s.position_mm->y(), s.position_mm->z());
      out << buf;
    }
    out << "\n";
  }
  WriteFileAtomically(path, out.str());
}

}  // namespace facecap
