#include "facecap/io/arkit_csv.h"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <sstream>

#include "facecap/core/error.h"
#include "facecap/core/file_io.h"

namespace facecap::io {
namespace {

const char* kRotations[9] = {"HeadYaw",     "HeadPitch",   "HeadRoll",      "LeftEyeYaw",  "LeftEyePitch",
                             "LeftEyeRoll", "RightEyeYaw", "RightEyePitch", "RightEyeRoll"};

std::vector<std::string> Split(const std::string& line) {
  std::vector<std::string> out;
  std::string cell;
  std::istringstream in(line);
  while (std::getline(in, cell, ',')) {
    while (!cell.empty() && (cell.back() == '\r' || cell.back() == ' ')) cell.pop_back();
    out.push_back(cell);
  }
  return out;
}

}  // namespace

std::string LiveLinkTimecode(double time_s, double fps) {
  const double t = std::max(0.0, time_s);
  const long long whole = static_cast<long long>(std::floor(t));
  const double in_second = (t - whole) * fps;
  long long frame = static_cast<long long>(std::floor(in_second + 1e-9));
  double fraction = in_second - frame;
  if (fraction < 0) fraction = 0;
  int milli = static_cast<int>(std::lround(fraction * 1000.0));
  if (milli >= 1000) milli = 999;
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%02lld:%02lld:%02lld:%02lld.%03d", whole / 3600, (whole / 60) % 60, whole % 60,
                frame, milli);
  return buf;
}

void WriteArkitCsv(const ArkitTake& take, const std::string& path) {
  if (!(take.fps > 0) || !std::isfinite(take.fps)) throw Error(path + ": the frame rate must be positive");
  if (take.values.size() != take.times_s.size())
    throw Error(path + ": " + std::to_string(take.times_s.size()) + " times but " + std::to_string(take.values.size()) +
                " rows of ARKit values");
  if (!take.head_yaw_pitch_roll_rad.empty() && take.head_yaw_pitch_roll_rad.size() != take.times_s.size())
    throw Error(path + ": " + std::to_string(take.head_yaw_pitch_roll_rad.size()) + " head poses for " +
                std::to_string(take.times_s.size()) + " frames");
  std::ostringstream out;
  out << "Timecode,BlendShapeCount";
  for (const auto& n : perform::ArkitChannelNames()) out << ',' << perform::LiveLinkName(n);
  for (const char* r : kRotations) out << ',' << r;
  out << '\n';
  char buf[48];
  for (size_t f = 0; f < take.times_s.size(); ++f) {
    if (!std::isfinite(take.times_s[f]) || take.times_s[f] < 0 || (f > 0 && !(take.times_s[f] > take.times_s[f - 1])))
      throw Error(path + ": frame " + std::to_string(f) + ": times must be finite, >= 0 and increasing");
    out << LiveLinkTimecode(take.times_s[f], take.fps) << ',' << (perform::kArkitChannelCount + 9);
    for (int c = 0; c < perform::kArkitChannelCount; ++c) {
      const double v = take.values[f][c];
      if (!std::isfinite(v))
        throw Error(path + ": frame " + std::to_string(f) + " channel " + perform::ArkitChannelNames()[c] + " is NaN");
      std::snprintf(buf, sizeof(buf), ",%.7g", v);
      out << buf;
    }
    const Eigen::Vector3d head =
        take.head_yaw_pitch_roll_rad.empty() ? Eigen::Vector3d::Zero() : take.head_yaw_pitch_roll_rad[f];
    if (!head.allFinite()) throw Error(path + ": frame " + std::to_string(f) + ": the head pose is NaN");
    for (int k = 0; k < 3; ++k) {
      std::snprintf(buf, sizeof(buf), ",%.7g", head[k]);
      out << buf;
    }
    out << ",0,0,0,0,0,0\n";
  }
  WriteFileAtomically(path, out.str());
}

ArkitTake ReadArkitCsv(const std::string& path, double fps) {
  std::ifstream in(path);
  if (!in) throw Error(path + ": cannot open");
  std::string line;
  if (!std::getline(in, line)) throw Error(path + ": the file is empty");
  const auto header = Split(line);
  std::map<std::string, int> column;
  for (size_t i = 0; i < header.size(); ++i) column[header[i]] = static_cast<int>(i);
  if (!column.count("Timecode")) throw Error(path + ":1: no Timecode column");
  std::vector<int> channel_col(perform::kArkitChannelCount, -1);
  for (size_t i = 0; i < header.size(); ++i)
    if (const auto c = perform::ArkitChannelIndex(header[i])) channel_col[*c] = static_cast<int>(i);
  for (int c = 0; c < perform::kArkitChannelCount; ++c)
    if (channel_col[c] < 0)
      throw Error(path + ":1: no column for " + perform::LiveLinkName(perform::ArkitChannelNames()[c]));
  ArkitTake take;
  take.fps = fps;
  int line_no = 1;
  while (std::getline(in, line)) {
    ++line_no;
    if (line.empty() || line == "\r") continue;
    const auto cells = Split(line);
    if (cells.size() != header.size())
      throw Error(path + ":" + std::to_string(line_no) + ": " + std::to_string(cells.size()) +
                  " columns, the header has " + std::to_string(header.size()));
    auto number = [&](int col) {
      char* end = nullptr;
      const double v = std::strtod(cells[col].c_str(), &end);
      if (cells[col].empty() || *end != '\0' || !std::isfinite(v))
        throw Error(path + ":" + std::to_string(line_no) + ": column '" + header[col] + "' is not a number ('" +
                    cells[col] + "')");
      return v;
    };
    int hh = 0, mm = 0, ss = 0, ff = 0, ms = 0;
    if (std::sscanf(cells[column["Timecode"]].c_str(), "%d:%d:%d:%d.%d", &hh, &mm, &ss, &ff, &ms) < 4)
      throw Error(path + ":" + std::to_string(line_no) + ": timecode '" + cells[column["Timecode"]] +
                  "' is not HH:MM:SS:FF.mmm");
    take.times_s.push_back(hh * 3600.0 + mm * 60.0 + ss + (ff + ms / 1000.0) / fps);
    perform::ArkitValues v;
    for (int c = 0; c < perform::kArkitChannelCount; ++c) v[c] = number(channel_col[c]);
    take.values.push_back(v);
    Eigen::Vector3d head = Eigen::Vector3d::Zero();
    for (int k = 0; k < 3; ++k)
      if (column.count(kRotations[k])) head[k] = number(column[kRotations[k]]);
    take.head_yaw_pitch_roll_rad.push_back(head);
  }
  return take;
}

}  // namespace facecap::io
