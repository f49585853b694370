#include "facecap/calib/printable_target.h"

#include <cmath>
#include <cstdint>
#include <fstream>
#include <iomanip>
#include <opencv2/imgcodecs.hpp>
#include <sstream>
#include <vector>

#include "facecap/core/error.h"
#include "facecap/core/file_io.h"

namespace facecap::calib {
namespace {

uint32_t Crc32(const unsigned char* data, size_t n, uint32_t crc = 0xffffffffu) {
  for (size_t i = 0; i < n; ++i) {
    crc ^= data[i];
    for (int k = 0; k < 8; ++k) crc = (crc >> 1) ^ (0xedb88320u & (0u - (crc & 1u)));
  }
  return crc;
}

void PutBe32(std::vector<unsigned char>* out, uint32_t v) {
  for (int s = 24; s >= 0; s -= 8) out->push_back(static_cast<unsigned char>(v >> s));
}

// Inserts a pHYs chunk (pixels per metre) after IHDR.
std::vector<unsigned char> WithPhys(const std::vector<unsigned char>& png, double dpi) {
  const size_t ihdr_end = 8 + 4 + 4 + 13 + 4;
  if (png.size() < ihdr_end) return png;
  std::vector<unsigned char> chunk;
  PutBe32(&chunk, 9);
  const size_t type_at = chunk.size();
  for (char c : std::string("pHYs")) chunk.push_back(static_cast<unsigned char>(c));
  const uint32_t ppm = static_cast<uint32_t>(std::lround(dpi / 0.0254));
  PutBe32(&chunk, ppm);
  PutBe32(&chunk, ppm);
  chunk.push_back(1);  // unit: metre
  PutBe32(&chunk, Crc32(chunk.data() + type_at, chunk.size() - type_at) ^ 0xffffffffu);
  std::vector<unsigned char> out(png.begin(), png.begin() + ihdr_end);
  out.insert(out.end(), chunk.begin(), chunk.end());
  out.insert(out.end(), png.begin() + ihdr_end, png.end());
  return out;
}

}  // namespace

cv::Mat RenderPrintableTarget(const PlanarTarget& t, double dpi) {
  if (!(dpi >= 50 && dpi <= 1200)) throw Error("printable target: dpi must be in 50..1200");
  if (!(t.width_mm > 0 && t.height_mm > 0)) throw Error("printable target: the target has no sheet size");
  const double mm_per_px = 25.4 / dpi;
  const int w = static_cast<int>(std::lround(t.width_mm / mm_per_px));
  const int h = static_cast<int>(std::lround(t.height_mm / mm_per_px));
  cv::Mat img(h, w, CV_8UC1);
  const int s = 4;
  for (int v = 0; v < h; ++v)
    for (int u = 0; u < w; ++u) {
      double sum = 0;
      for (int j = 0; j < s; ++j)
        for (int i = 0; i < s; ++i) {
          const double x = t.sheet_origin_mm.x() + (u + (i + 0.5) / s) * mm_per_px;
          const double y = t.sheet_origin_mm.y() + (v + (j + 0.5) / s) * mm_per_px;
          const float r = t.IntensityAt(x, y);
          sum += r < 0 ? 1.0 : r;
        }
      img.at<uchar>(v, u) = static_cast<uchar>(std::lround(255 * sum / (s * s)));
    }
  return img;
}

std::string PrintableTargetSvg(const PlanarTarget& t) {
  std::ostringstream o;
  o << std::setprecision(10);
  const double x0 = t.sheet_origin_mm.x(), y0 = t.sheet_origin_mm.y();
  o << "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
    << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << t.width_mm << "mm\" height=\"" << t.height_mm
    << "mm\" viewBox=\"" << x0 << ' ' << y0 << ' ' << t.width_mm << ' ' << t.height_mm << "\">\n"
    << "<!-- facecap target " << t.spec << "; print at 100% scale; units mm -->\n"
    << "<rect x=\"" << x0 << "\" y=\"" << y0 << "\" width=\"" << t.width_mm << "\" height=\"" << t.height_mm
    << "\" fill=\"white\"/>\n";
  if (t.kind == TargetKind::kChessboard) {
    for (int r = -1; r < t.rows; ++r)
      for (int c = -1; c < t.cols; ++c)
        if (((c + r) & 1) == 0)
          o << "<rect x=\"" << c * t.pitch_mm << "\" y=\"" << r * t.pitch_mm << "\" width=\"" << t.pitch_mm
            << "\" height=\"" << t.pitch_mm << "\" fill=\"black\"/>\n";
  } else {
    for (size_t i = 0; i < t.points_mm.size(); ++i)
      o << "<circle cx=\"" << t.points_mm[i].x() << "\" cy=\"" << t.points_mm[i].y() << "\" r=\""
        << (i < t.radii_mm.size() ? t.radii_mm[i] : t.circle_radius_mm) << "\" fill=\"black\"/>\n";
  }
  o << "</svg>\n";
  return o.str();
}

void WritePrintableTarget(const PlanarTarget& t, const std::string& path, double dpi) {
  auto ends_with = [&](const std::string& ext) {
    return path.size() >= ext.size() && path.compare(path.size() - ext.size(), ext.size(), ext) == 0;
  };
  if (ends_with(".svg")) {
    WriteFileAtomically(path, PrintableTargetSvg(t));
  } else if (ends_with(".png")) {
    std::vector<unsigned char> png;
    if (!cv::imencode(".png", RenderPrintableTarget(t, dpi), png)) throw Error(path + ": PNG encoding failed");
    png = WithPhys(png, dpi);
    WriteFileAtomically(path, std::string(png.begin(), png.end()));
  } else {
    throw Error(path + ": unknown extension (use .png or .svg)");
  }
}

}  // namespace facecap::calib
