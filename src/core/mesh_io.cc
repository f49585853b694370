#include "facecap/core/mesh_io.h"

#include <OpenMesh/Core/IO/MeshIO.hh>
#include <OpenMesh/Core/Mesh/PolyMesh_ArrayKernelT.hh>
#include <cmath>
#include <cstdio>
#include <filesystem>

#include "facecap/core/error.h"

namespace facecap {
namespace {

using PolyMesh = OpenMesh::PolyMesh_ArrayKernelT<>;

double ScaleToMm(MeshUnits units) {
  switch (units) {
    case MeshUnits::kCentimetres: return 10.0;
    case MeshUnits::kMetres: return 1000.0;
    default: return 1.0;
  }
}

// A human head is ~150-250 mm across: a largest extent under 1 reads as metres, under 60 as
// centimetres (the ICT FaceKit face is ~30 units across), otherwise millimetres.
MeshUnits GuessUnits(const Bounds& raw) {
  const float extent = raw.Size().maxCoeff();
  if (extent < 1.0f) return MeshUnits::kMetres;
  if (extent < 60.0f) return MeshUnits::kCentimetres;
  return MeshUnits::kMillimetres;
}

}  // namespace

const char* MeshUnitsName(MeshUnits units) {
  switch (units) {
    case MeshUnits::kAuto: return "auto";
    case MeshUnits::kMillimetres: return "mm";
    case MeshUnits::kCentimetres: return "cm";
    case MeshUnits::kMetres: return "m";
  }
  return "?";
}

Mesh LoadMesh(const std::string& path, const MeshLoadOptions& options, MeshLoadReport* report) {
  namespace fs = std::filesystem;
  if (!(options.extra_scale > 0) || !std::isfinite(options.extra_scale))
    throw Error(path + ": the scale must be a positive number");
  std::error_code ec;
  if (!fs::exists(path, ec)) throw Error(path + ": no such file");
  if (fs::is_directory(path, ec)) throw Error(path + ": is a folder, not a mesh file");
  if (fs::file_size(path, ec) == 0) throw Error(path + ": the file is empty");

  PolyMesh poly;
  OpenMesh::IO::Options read_options;
  if (!OpenMesh::IO::read_mesh(poly, path, read_options))
    throw Error(path + ": not a readable mesh (corrupt content, or not OBJ/PLY/OFF/STL)");
  if (poly.n_faces() == 0) throw Error(path + ": the mesh has no faces");

  Mesh mesh;
  mesh.positions_mm.reserve(poly.n_vertices());
  for (auto vh : poly.vertices()) {
    const auto& p = poly.point(vh);
    for (int k = 0; k < 3; ++k)
      if (!std::isfinite(p[k]))
        throw Error(path + ": vertex " + std::to_string(vh.idx() + 1) +
                    " has a NaN or infinite coordinate");
    mesh.positions_mm.emplace_back(p[0], p[1], p[2]);
  }
  int polygons_split = 0;
  for (auto fh : poly.faces()) {
    std::vector<int> corners;
    for (auto vh : poly.fv_range(fh)) corners.push_back(vh.idx());
    if (corners.size() < 3) continue;
    if (corners.size() > 3) ++polygons_split;
    for (size_t k = 1; k + 1 < corners.size(); ++k)
      mesh.triangles.emplace_back(corners[0], corners[k], corners[k + 1]);
  }
  if (mesh.triangles.empty()) throw Error(path + ": the mesh has no faces");

  const MeshUnits units =
      options.units == MeshUnits::kAuto ? GuessUnits(ComputeBounds(mesh.positions_mm)) : options.units;
  const float scale = static_cast<float>(ScaleToMm(units) * options.extra_scale);
  if (scale != 1.f)
    for (auto& p : mesh.positions_mm) p *= scale;
  if (report) {
    report->path = path;
    report->units_detected = units;
    report->scale_to_mm = scale;
    report->quads_split = polygons_split;
    report->bounds_mm = ComputeBounds(mesh.positions_mm);
  }
  return mesh;
}

void SaveObj(const std::vector<Eigen::Vector3f>& positions,
             const std::vector<Eigen::Vector3i>& triangles, const std::string& path) {
  const std::string tmp = path + ".tmp";
  std::FILE* f = std::fopen(tmp.c_str(), "w");
  if (!f) throw Error(path + ": cannot open for writing (does the folder exist?)");
  bool ok = std::fprintf(f, "# facecap mesh, millimetres, +Y up, +Z out of the face\n") > 0;
  for (const auto& p : positions)
    ok = ok && std::fprintf(f, "v %.6f %.6f %.6f\n", p.x(), p.y(), p.z()) > 0;
  for (const auto& t : triangles)
    ok = ok && std::fprintf(f, "f %d %d %d\n", t[0] + 1, t[1] + 1, t[2] + 1) > 0;
  ok = (std::fflush(f) == 0) && ok;
  ok = (std::fclose(f) == 0) && ok;
  if (!ok) {
    std::remove(tmp.c_str());
    throw Error(path + ": write failed (disk full?); the previous file, if any, is untouched");
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    std::remove(tmp.c_str());
    throw Error(path + ": cannot replace the file: " + ec.message());
  }
}

void SaveObj(const Mesh& mesh, const std::string& path) { SaveObj(mesh.positions_mm, mesh.triangles, path); }

}  // namespace facecap
