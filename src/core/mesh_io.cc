#include "facecap/core/mesh_io.h"

#include <OpenMesh/Core/IO/MeshIO.hh>
#include <OpenMesh/Core/Mesh/PolyMesh_ArrayKernelT.hh>
#include <OpenMesh/Core/System/omstream.hh>
#include <algorithm>
#include <cfloat>
#include <cstdint>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "facecap/core/error.h"
#include "facecap/core/file_io.h"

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

std::string Lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return std::tolower(c); });
  return s;
}

// Parses a coordinate token; false for a non-number, NaN, or a value beyond float's range.
bool ParseCoordinate(const std::string& token, float* value) {
  char* end = nullptr;
  const double v = std::strtod(token.c_str(), &end);
  if (end == token.c_str() || *end != '\0' || !std::isfinite(v) || std::abs(v) > FLT_MAX) return false;
  *value = static_cast<float>(v);
  return true;
}

void CheckVertexLine(const std::string& path, int line_number, std::istringstream& fields) {
  for (int k = 0; k < 3; ++k) {
    std::string token;
    float value;
    if (!(fields >> token))
      throw Error(path + ": line " + std::to_string(line_number) + ": a vertex needs 3 coordinates");
    if (!ParseCoordinate(token, &value))
      throw Error(path + ": line " + std::to_string(line_number) + ": vertex coordinate '" + token +
                  "' is not a finite number (NaN or infinite)");
  }
}

// OpenMesh's readers can stop silently at a bad number (dropping the rest of the mesh) or spin on
// a damaged binary header, so facecap checks the file's structure first and names the line.
void ValidateMeshFile(const std::string& path) {
  const std::string ext = Lower(std::filesystem::path(path).extension().string());
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(path + ": cannot be read (permissions?)");
  const auto size = std::filesystem::file_size(path);
  std::string line;
  int line_number = 0;
  if (ext == ".obj") {
    while (std::getline(in, line)) {
      ++line_number;
      std::istringstream fields(line);
      std::string keyword;
      fields >> keyword;
      if (keyword == "v") CheckVertexLine(path, line_number, fields);
    }
  } else if (ext == ".off") {
    std::vector<std::string> tokens;
    // Header: OFF, then vertex, face and edge counts; then one vertex per line.
    long vertices = -1;
    while (std::getline(in, line)) {
      ++line_number;
      const size_t hash = line.find('#');
      if (hash != std::string::npos) line.resize(hash);
      std::istringstream fields(line);
      std::string first;
      if (!(fields >> first)) continue;
      if (vertices < 0) {
        if (first.find("OFF") != std::string::npos) {
          if (!(fields >> first)) continue;  // counts on the next line
        }
        char* end = nullptr;
        vertices = std::strtol(first.c_str(), &end, 10);
        if (*end != '\0' || vertices < 0)
          throw Error(path + ": line " + std::to_string(line_number) + ": malformed OFF header");
        continue;
      }
      if (vertices == 0) break;
      std::istringstream vertex_fields(line);
      CheckVertexLine(path, line_number, vertex_fields);
      --vertices;
    }
  } else if (ext == ".ply") {
    std::string header;
    bool ended = false, binary = false;
    long vertices = 0, faces = 0;
    while (std::getline(in, line) && header.size() < 65536) {
      ++line_number;
      if (!line.empty() && line.back() == '\r') line.pop_back();
      header += line + "\n";
      std::istringstream fields(line);
      std::string keyword, what;
      fields >> keyword;
      if (line_number == 1 && keyword != "ply") throw Error(path + ": not a PLY file (no 'ply' magic)");
      if (keyword == "format") {
        fields >> what;
        binary = what != "ascii";
      } else if (keyword == "element") {
        long count = -1;
        fields >> what >> count;
        if (count < 0) throw Error(path + ": line " + std::to_string(line_number) + ": malformed element count");
        if (what == "vertex") vertices = count;
        if (what == "face") faces = count;
      } else if (keyword == "end_header") {
        ended = true;
        break;
      }
    }
    if (!ended) throw Error(path + ": damaged PLY header (no end_header)");
    // The smallest possible body: 3 floats per vertex, a count byte + 3 indices per face.
    const auto body = size - static_cast<std::uintmax_t>(in.tellg() < 0 ? size : static_cast<std::uintmax_t>(in.tellg()));
    if (binary && body < static_cast<std::uintmax_t>(vertices) * 12 + static_cast<std::uintmax_t>(faces) * 13)
      throw Error(path + ": truncated PLY file (the header announces " + std::to_string(vertices) +
                  " vertices and " + std::to_string(faces) + " faces)");
    if (!binary) {
      for (long v = 0; v < vertices && std::getline(in, line); ++v) {
        ++line_number;
        std::istringstream fields(line);
        CheckVertexLine(path, line_number, fields);
      }
    }
  } else if (ext == ".stl") {
    char head[6] = {0};
    in.read(head, 5);
    if (std::string(head, 5) == "solid") {
      while (std::getline(in, line)) {
        ++line_number;
        std::istringstream fields(line);
        std::string keyword;
        fields >> keyword;
        if (keyword == "vertex") CheckVertexLine(path, line_number, fields);
      }
    } else {
      // Binary STL: 80-byte header, a 32-bit triangle count, 50 bytes per triangle.
      in.seekg(80);
      uint32_t count = 0;
      in.read(reinterpret_cast<char*>(&count), 4);
      if (!in || size != 84 + 50ull * count)
        throw Error(path + ": damaged binary STL (size does not match its triangle count)");
    }
  } else {
    throw Error(path + ": unknown mesh format '" + ext + "' (use OBJ, PLY, OFF or STL)");
  }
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

  ValidateMeshFile(path);

  // OpenMesh reports problems on its own streams; facecap reports them as errors instead.
  omerr().disable();
  omlog().disable();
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
  std::string text = "# facecap mesh, millimetres, +Y up, +Z out of the face\n";
  text.reserve(text.size() + positions.size() * 36 + triangles.size() * 24);
  char line[96];
  for (const auto& p : positions) {
    const int n = std::snprintf(line, sizeof(line), "v %.6f %.6f %.6f\n", p.x(), p.y(), p.z());
    text.append(line, n);
  }
  for (const auto& t : triangles) {
    const int n = std::snprintf(line, sizeof(line), "f %d %d %d\n", t[0] + 1, t[1] + 1, t[2] + 1);
    text.append(line, n);
  }
  WriteFileAtomically(path, text);
}

void SaveObj(const Mesh& mesh, const std::string& path) { SaveObj(mesh.positions_mm, mesh.triangles, path); }

}  // namespace facecap
