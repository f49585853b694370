#include "facecap/io/c3d_reader.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <iterator>

#include "facecap/core/error.h"

namespace facecap {
namespace {

int16_t I16(const uint8_t* p) { return static_cast<int16_t>(p[0] | (p[1] << 8)); }
float F32(const uint8_t* p) {
  uint32_t u = p[0] | (p[1] << 8) | (p[2] << 16) | (static_cast<uint32_t>(p[3]) << 24);
  float f;
  std::memcpy(&f, &u, 4);
  return f;
}

}  // namespace

std::vector<std::string> C3dParameter::Strings() const {
  if (type != -1) throw Error("C3D parameter is not a character array");
  std::vector<std::string> out;
  const int width = dims.empty() ? static_cast<int>(data.size()) : dims[0];
  const int count = dims.size() >= 2 ? dims[1] : 1;
  if (width < 0 || count < 0 || static_cast<size_t>(width) * static_cast<size_t>(count) > data.size())
    throw Error("C3D parameter: its dimensions " + std::to_string(width) + "x" + std::to_string(count) +
                " exceed its " + std::to_string(data.size()) + " bytes");
  for (int c = 0; c < count; ++c) {
    std::string s(data.begin() + c * width, data.begin() + (c + 1) * width);
    while (!s.empty() && (s.back() == ' ' || s.back() == '\0')) s.pop_back();
    out.push_back(s);
  }
  return out;
}

double C3dParameter::Number(size_t i) const {
  const int size = type == 4 ? 4 : type == 2 ? 2 : type == 1 ? 1 : 0;
  if (!size || (i + 1) * size > data.size()) throw Error("C3D parameter has no numeric element " + std::to_string(i));
  const uint8_t* p = data.data() + i * size;
  if (type == 4) return F32(p);
  if (type == 2) return I16(p);
  return static_cast<int8_t>(p[0]);
}

C3dFile ReadC3d(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(path + ": cannot open C3D file");
  const std::vector<uint8_t> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  auto fail = [&](const std::string& what) { throw Error(path + ": " + what); };
  if (bytes.size() < 1024) fail("too short for a C3D header and parameter block");
  C3dFile c;
  const uint8_t* h = bytes.data();
  c.parameter_block = h[0];
  c.key = h[1];
  if (c.key != 0x50) fail("header key is not 0x50 (not a C3D file)");
  c.point_count = I16(h + 2);
  c.analog_per_frame = I16(h + 4);
  c.first_frame = static_cast<uint16_t>(I16(h + 6));
  c.last_frame = static_cast<uint16_t>(I16(h + 8));
  c.max_gap = I16(h + 10);
  c.header_scale = F32(h + 12);
  c.data_start_block = I16(h + 16);
  c.header_rate = F32(h + 20);
  const size_t pstart = 512 * static_cast<size_t>(c.parameter_block - 1);
  if (c.parameter_block < 2 || pstart + 4 > bytes.size()) fail("parameter section outside the file");
  const uint8_t* ph = bytes.data() + pstart;
  if (ph[1] != 0x50) fail("parameter section key is not 0x50");
  c.parameter_blocks = ph[2];
  c.processor_type = ph[3];
  if (c.processor_type != 84) fail("only Intel byte order (processor type 84) is supported");
  const size_t pend = pstart + 512 * static_cast<size_t>(c.parameter_blocks);
  if (pend > bytes.size()) fail("parameter section runs past the end of the file");
  std::map<int, std::string> groups;
  struct Pending {
    int group;
    std::string name;
    C3dParameter p;
  };
  std::vector<Pending> pending;
  size_t pos = pstart + 4;
  while (pos + 2 <= pend) {
    // C3D stores these bytes signed (a negative length: a locked parameter; a negative id: a group).
    const int name_len = std::abs(static_cast<int8_t>(bytes[pos]));  // NOLINT(bugprone-signed-char-misuse)
    const int id = static_cast<int8_t>(bytes[pos + 1]);              // NOLINT(bugprone-signed-char-misuse)
    if (name_len == 0) break;
    if (pos + 4 + name_len > pend) fail("parameter name runs past the section");
    const std::string name(bytes.begin() + pos + 2, bytes.begin() + pos + 2 + name_len);
    const size_t off_pos = pos + 2 + name_len;
    const int offset = static_cast<uint16_t>(I16(bytes.data() + off_pos));
    size_t q = off_pos + 2;
    if (id < 0) {
      groups[-id] = name;
    } else {
      C3dParameter p;
      if (q + 2 > pend) fail("parameter '" + name + "' runs past the section");
      p.type = static_cast<int8_t>(bytes[q++]);  // NOLINT(bugprone-signed-char-misuse): -1 = char, signed
      if (p.type != -1 && p.type != 1 && p.type != 2 && p.type != 4) fail("parameter '" + name + "' has bad type");
      const int nd = bytes[q++];
      if (q + nd > pend) fail("parameter '" + name + "' dimensions run past the section");
      size_t count = 1;
      for (int k = 0; k < nd; ++k) {
        p.dims.push_back(bytes[q++]);
        count *= p.dims.back();
      }
      const size_t size = count * std::abs(p.type);
      if (q + size + 1 > pend) fail("parameter '" + name + "' data runs past the section");
      p.data.assign(bytes.begin() + q, bytes.begin() + q + size);
      q += size;
      const int dl = bytes[q++];
      if (q + dl <= pend) p.description.assign(bytes.begin() + q, bytes.begin() + q + dl);
      pending.push_back({id, name, p});
    }
    if (offset == 0) break;
    pos = off_pos + offset;
  }
  for (auto& pp : pending) {
    const auto g = groups.find(pp.group);
    if (g == groups.end()) fail("parameter '" + pp.name + "' belongs to no group");
    c.parameters[g->second + ":" + pp.name] = pp.p;
  }
  auto param = [&](const std::string& key) -> const C3dParameter& {
    const auto it = c.parameters.find(key);
    if (it == c.parameters.end()) fail("missing parameter " + key);
    return it->second;
  };
  // Counts as whole numbers in range before any cast (a float of 1e30 cast to int is undefined).
  auto whole = [&](const std::string& key, double lo, double hi) {
    const double v = param(key).Number();
    if (!(v >= lo && v <= hi) || v != std::floor(v))
      fail(key + " must be a whole number in [" + std::to_string(static_cast<int>(lo)) + ", " +
           std::to_string(static_cast<int>(hi)) + "]");
    return static_cast<int>(v);
  };
  const int used = whole("POINT:USED", 0, 32767);
  if (used != c.point_count) fail("POINT:USED disagrees with the header's point count");
  const double scale = param("POINT:SCALE").Number();
  if (!std::isfinite(scale) || scale == 0) fail("POINT:SCALE must be a non-zero number");
  const int data_start = whole("POINT:DATA_START", 2, 32767);
  if (data_start != c.data_start_block) fail("POINT:DATA_START disagrees with the header");
  c.trajectories.rate_hz = param("POINT:RATE").Number();
  c.trajectories.first_frame = c.first_frame;
  c.trajectories.labels = param("POINT:LABELS").Strings();
  if (static_cast<int>(c.trajectories.labels.size()) < used) fail("fewer POINT:LABELS than points");
  c.trajectories.labels.resize(used);
  const int frames = std::max(0, c.last_frame - c.first_frame + 1);
  const bool is_float = scale < 0;
  const size_t point_bytes = is_float ? 16 : 8;
  const size_t dstart = 512 * static_cast<size_t>(data_start - 1);
  if (c.analog_per_frame != 0) fail("analog data is not supported");
  if (dstart + static_cast<size_t>(frames) * used * point_bytes > bytes.size()) fail("point data truncated");
  const double unit = std::abs(scale);
  for (int f = 0; f < frames; ++f) {
    std::vector<MarkerTrajectories::Sample> row(used);
    std::vector<int> masks(used, 0);
    for (int m = 0; m < used; ++m) {
      const uint8_t* p = bytes.data() + dstart + (static_cast<size_t>(f) * used + m) * point_bytes;
      double x, y, z;
      int word;
      if (is_float) {
        x = F32(p), y = F32(p + 4), z = F32(p + 8);
        const float w = F32(p + 12);
        word = std::isfinite(w) && std::abs(w) < 65536.f ? static_cast<int>(std::lround(w)) : -1;
      } else {
        x = I16(p) * scale, y = I16(p + 2) * scale, z = I16(p + 4) * scale;
        word = I16(p + 6);
      }
      if (word < 0) continue;  // gap
      row[m].position_mm = Eigen::Vector3d(x, y, z);
      row[m].residual = (word & 0xff) * unit;
      masks[m] = (word >> 8) & 0x7f;
    }
    c.trajectories.frames.push_back(row);
    c.camera_masks.push_back(masks);
  }
  return c;
}

}  // namespace facecap
