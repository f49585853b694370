#include "facecap/capture/test_head_mesh.h"

#include <cmath>

#include "facecap/core/error.h"

namespace facecap {

void TestHeadOptions::Check() const {
  if (!(half_width_mm > 0 && half_height_mm > 0 && half_depth_mm > 0)) {
    throw Error("TestHeadOptions: semi-axes must be > 0");
  }
  if (!(nose_sigma_mm > 0) || !(nose_height_mm >= 0)) {
    throw Error("TestHeadOptions: nose_sigma_mm must be > 0 and nose_height_mm >= 0");
  }
  if (columns < 4 || rows < 4) throw Error("TestHeadOptions: need at least 4 rows and 4 columns");
}

Mesh MakeTestHead(const TestHeadOptions& o) {
  o.Check();
  Mesh mesh;
  const double lon0 = -100 * M_PI / 180, lon1 = 100 * M_PI / 180;
  const double lat0 = -70 * M_PI / 180, lat1 = 75 * M_PI / 180;
  for (int r = 0; r <= o.rows; ++r) {
    const double lat = lat0 + (lat1 - lat0) * r / o.rows;
    for (int c = 0; c <= o.columns; ++c) {
      const double lon = lon0 + (lon1 - lon0) * c / o.columns;
      const double dx = std::cos(lat) * std::sin(lon), dy = std::sin(lat), dz = std::cos(lat) * std::cos(lon);
      double x = o.half_width_mm * dx, y = o.half_height_mm * dy, z = o.half_depth_mm * dz;
      if (z > 0) {
        const double d2 = x * x + (y - o.nose_y_mm) * (y - o.nose_y_mm);
        z += o.nose_height_mm * std::exp(-d2 / (2 * o.nose_sigma_mm * o.nose_sigma_mm));
      }
      mesh.positions_mm.emplace_back(static_cast<float>(x), static_cast<float>(y), static_cast<float>(z));
    }
  }
  const int stride = o.columns + 1;
  for (int r = 0; r < o.rows; ++r) {
    for (int c = 0; c < o.columns; ++c) {
      const int a = r * stride + c, b = a + 1, d = a + stride, e = d + 1;
      // Longitude grows to +X, latitude to +Y: (a, b, e) is counter-clockwise seen from outside.
      mesh.triangles.emplace_back(a, b, e);
      mesh.triangles.emplace_back(a, e, d);
    }
  }
  return mesh;
}

}  // namespace facecap
