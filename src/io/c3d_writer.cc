#include "facecap/io/c3d_writer.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>

#include "facecap/core/error.h"
#include "facecap/core/file_io.h"

namespace facecap {
namespace {

// Little-endian (Intel) byte buffer.
struct Bytes {
  std::vector<uint8_t> b;
  void u8(uint8_t v) { b.push_back(v); }
  void i8(int8_t v) { b.push_back(static_cast<uint8_t>(v)); }
  void i16(int16_t v) {
    const uint16_t u = static_cast<uint16_t>(v);
    b.push_back(u & 0xff);
    b.push_back(u >> 8);
  }
  void f32(float v) {
    uint32_t u;
    std::memcpy(&u, &v, 4);
    for (int k = 0; k < 4; ++k) b.push_back((u >> (8 * k)) & 0xff);
  }
  void str(const std::string& s) { b.insert(b.end(), s.begin(), s.end()); }
};

// The parameter section: groups and parameters, each linked to the next by a byte offset.
class ParameterWriter {
 public:
  void Group(int id, const std::string& name, const std::string& desc) {
    Start(static_cast<int8_t>(-id), name);
    Desc(desc);
  }
  void Int(int group, const std::string& name, const std::vector<int16_t>& values, const std::string& desc,
           bool scalar = true) {
    Start(static_cast<int8_t>(group), name);
    out_.i8(2);
    if (scalar && values.size() == 1) {
      out_.u8(0);
    } else {
      out_.u8(1);
      out_.u8(static_cast<uint8_t>(values.size()));
    }
    for (int16_t v : values) out_.i16(v);
    Desc(desc);
  }
  void Float(int group, const std::string& name, float value, const std::string& desc) {
    Start(static_cast<int8_t>(group), name);
    out_.i8(4);
    out_.u8(0);
    out_.f32(value);
    Desc(desc);
  }
  // A char matrix: `width` characters by strings.size() columns (dims [width, n]); a single
  // string with `as_vector` is stored with dims [len].
  void Chars(int group, const std::string& name, const std::vector<std::string>& strings, const std::string& desc,
             bool as_vector = false) {
    Start(static_cast<int8_t>(group), name);
    out_.i8(-1);
    size_t width = 1;
    for (const auto& s : strings) width = std::max(width, s.size());
    if (as_vector) {
      out_.u8(1);
      out_.u8(static_cast<uint8_t>(width));
      std::string s = strings.empty() ? "" : strings[0];
      s.resize(width, ' ');
      out_.str(s);
    } else {
      out_.u8(2);
      out_.u8(static_cast<uint8_t>(width));
      out_.u8(static_cast<uint8_t>(strings.size()));
      for (std::string s : strings) {
        s.resize(width, ' ');
        out_.str(s);
      }
    }
    Desc(desc);
  }
  // Closes the chain (the last item's offset is 0) and returns the bytes.
  std::vector<uint8_t> Finish() {
    if (last_offset_pos_ >= 0) {
      out_.b[last_offset_pos_] = 0;
      out_.b[last_offset_pos_ + 1] = 0;
    }
    return out_.b;
  }

 private:
  void Start(int8_t id, const std::string& name) {
    Link();
    out_.i8(static_cast<int8_t>(name.size()));
    out_.i8(id);
    out_.str(name);
    last_offset_pos_ = static_cast<int>(out_.b.size());
    out_.i16(0);  // patched by the next item
  }
  void Desc(const std::string& d) {
    out_.u8(static_cast<uint8_t>(d.size()));
    out_.str(d);
  }
  void Link() {
    if (last_offset_pos_ < 0) return;
    // Offset from the offset field itself to the next item's first byte.
    const int off = static_cast<int>(out_.b.size()) - last_offset_pos_;
    out_.b[last_offset_pos_] = off & 0xff;
    out_.b[last_offset_pos_ + 1] = (off >> 8) & 0xff;
  }
  Bytes out_;
  int last_offset_pos_ = -1;
};

}  // namespace

void WriteC3d(const std::string& path, const MarkerTrajectories& t) {
  t.Validate(path);
  const int n = static_cast<int>(t.labels.size());
  const int frames = t.frame_count();
  if (n > 255) throw Error(path + ": C3D POINT:LABELS holds at most 255 markers (got " + std::to_string(n) + ")");
  if (t.first_frame + frames - 1 > 65535) throw Error(path + ": more than 65535 frames do not fit the C3D header");
  for (const auto& l : t.labels)
    if (l.size() > 255) throw Error(path + ": marker label '" + l.substr(0, 20) + "...' is too long");

  enum { kPoint = 1, kAnalog = 2, kTrial = 3, kManufacturer = 4 };
  // Parameter blocks are needed before DATA_START is known: write once to size, then for real.
  auto params = [&](int data_start) {
    ParameterWriter w;
    w.Group(kPoint, "POINT", "3-D point parameters");
    w.Int(kPoint, "USED", {static_cast<int16_t>(n)}, "number of 3-D points");
    w.Float(kPoint, "SCALE", kC3dPointScale, "negative: floating point; |scale| = residual unit (px)");
    w.Float(kPoint, "RATE", static_cast<float>(t.rate_hz), "3-D frame rate, Hz");
    w.Int(kPoint, "DATA_START", {static_cast<int16_t>(data_start)}, "first block of 3-D data");
    w.Int(kPoint, "FRAMES", {static_cast<int16_t>(static_cast<uint16_t>(frames))}, "number of frames");
    w.Chars(kPoint, "LABELS", t.labels, "marker labels");
    w.Chars(kPoint, "DESCRIPTIONS", std::vector<std::string>(n, "facecap marker"), "marker descriptions");
    w.Chars(kPoint, "UNITS", {"mm"}, "3-D units", true);
    w.Group(kAnalog, "ANALOG", "analog data parameters");
    w.Int(kAnalog, "USED", {0}, "no analog channels");
    w.Float(kAnalog, "RATE", 0.0f, "analog sample rate");
    w.Group(kTrial, "TRIAL", "trial parameters");
    const uint32_t first = static_cast<uint32_t>(t.first_frame);
    const uint32_t last = static_cast<uint32_t>(t.first_frame + frames - 1);
    w.Int(kTrial, "ACTUAL_START_FIELD", {static_cast<int16_t>(first & 0xffff), static_cast<int16_t>(first >> 16)},
          "first frame (low, high words)", false);
    w.Int(kTrial, "ACTUAL_END_FIELD", {static_cast<int16_t>(last & 0xffff), static_cast<int16_t>(last >> 16)},
          "last frame (low, high words)", false);
    w.Group(kManufacturer, "MANUFACTURER", "software that wrote the file");
    w.Chars(kManufacturer, "COMPANY", {"facecap"}, "", true);
    w.Chars(kManufacturer, "SOFTWARE", {"facecap track"}, "", true);
    return w.Finish();
  };
  std::vector<uint8_t> body = params(0);
  const int param_blocks = static_cast<int>((4 + body.size() + 511) / 512);
  const int data_start = 2 + param_blocks;
  body = params(data_start);

  // Header block (256 words).
  Bytes h;
  h.u8(2);     // word 1: parameter section starts at block 2 ...
  h.u8(0x50);  // ... and the C3D key
  h.i16(static_cast<int16_t>(n));
  h.i16(0);  // analog measurements per 3-D frame
  h.i16(static_cast<int16_t>(static_cast<uint16_t>(t.first_frame)));
  h.i16(static_cast<int16_t>(static_cast<uint16_t>(t.first_frame + frames - 1)));
  h.i16(10);  // maximum interpolation gap
  h.f32(kC3dPointScale);
  h.i16(static_cast<int16_t>(data_start));
  h.i16(0);  // analog samples per 3-D frame
  h.f32(static_cast<float>(t.rate_hz));
  h.b.resize(512, 0);
  // Word 150: key 12345 = 4-character event labels supported (no events).
  h.b[2 * 149] = 12345 & 0xff;
  h.b[2 * 149 + 1] = 12345 >> 8;

  Bytes p;
  p.u8(1);  // reserved
  p.u8(0x50);
  p.u8(static_cast<uint8_t>(param_blocks));
  p.u8(84);  // processor type: Intel
  p.b.insert(p.b.end(), body.begin(), body.end());
  p.b.resize(512 * param_blocks, 0);

  Bytes d;
  d.b.reserve(static_cast<size_t>(frames) * n * 16);
  const float scale = std::abs(kC3dPointScale);
  for (const auto& row : t.frames)
    for (const auto& s : row) {
      if (!s.position_mm) {
        d.f32(0);
        d.f32(0);
        d.f32(0);
        d.f32(-1.0f);
        continue;
      }
      d.f32(static_cast<float>(s.position_mm->x()));
      d.f32(static_cast<float>(s.position_mm->y()));
      d.f32(static_cast<float>(s.position_mm->z()));
      int residual = 0;
      int mask = 0;
      if (s.residual > 0) {
        residual = std::clamp(static_cast<int>(std::lround(s.residual / scale)), 1, 255);
        mask = 0x03;  // seen by both cameras
      }
      d.f32(static_cast<float>((mask << 8) | residual));
    }
  d.b.resize(((d.b.size() + 511) / 512) * 512, 0);

  AtomicFileWriter out(path);
  out.Write(h.b.data(), h.b.size());
  out.Write(p.b.data(), p.b.size());
  out.Write(d.b.data(), d.b.size());
  out.Commit();
}

}  // namespace facecap
