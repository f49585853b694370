// The mesh vertex nearest to each marker of a layout (the tests' stand-in for clicking each
// marker's vertex): shared by the tests that write marker takes of the default face.
#pragma once

#include <vector>

#include "facecap/core/mesh.h"
#include "facecap/tracking/marker_layout.h"

namespace facecap::testing {

inline std::vector<int> NearestLayoutVertices(const Mesh& mesh, const MarkerLayout& layout) {
  std::vector<int> vertex;
  for (const auto& m : layout.markers) {
    int best = 0;
    for (int v = 0; v < mesh.VertexCount(); ++v)
      if ((mesh.positions_mm[v].cast<double>() - m.position_mm).squaredNorm() <
          (mesh.positions_mm[best].cast<double>() - m.position_mm).squaredNorm())
        best = v;
    vertex.push_back(best);
  }
  return vertex;
}

}  // namespace facecap::testing
