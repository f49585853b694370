#include "facecap/core/mesh_io.h"

#include <OpenMesh/Core/IO/MeshIO.hh>
#include <OpenMesh/Core/Mesh/PolyMesh_ArrayKernelT.hh>
#include <OpenMesh/Core/System/omstream.hh>
#include <algorithm>
#include <cerrno>
#include <cfloat>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <set>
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

// Sane limits: far beyond any face scan (ICT's full head: 26k vertices), far below what would
// exhaust memory. A header announcing more is refused before anything is allocated.
constexpr unsigned long long kMaxMeshVertices = 50'000'000ull;
constexpr unsigned long long kMaxMeshFaces = 100'000'000ull;

std::string Line(const std::string& path, long line_number) { return path + ": line " + std::to_string(line_number); }

// A count from a header: digits only, no sign, no overflow, at most `limit`.
unsigned long long ParseCount(const std::string& token, unsigned long long limit, const std::string& where,
                              const char* what) {
  if (token.empty() || token.find_first_not_of("0123456789") != std::string::npos)
    throw Error(where + ": malformed " + what + " count '" + token + "'");
  errno = 0;
  const unsigned long long n = std::strtoull(token.c_str(), nullptr, 10);
  if (errno == ERANGE || n > limit)
    throw Error(where + ": " + what + " count " + token + " is beyond facecap's limit of " + std::to_string(limit));
  return n;
}

// What the file's own structure says, for checking what OpenMesh read against it.
struct MeshFileFacts {
  unsigned long long faces_declared = 0;  // faces the file holds (OBJ f lines, PLY/OFF counts)
  bool faces_known = false;
};

// Counts out-of-range corner indices of face lines; refuses the file naming the count and the first.
struct FaceIndexCheck {
  long long bad_faces = 0, first_line = 0, first_index = 0;
  void Add(long long line, long long index) {
    if (bad_faces++ == 0) first_line = line, first_index = index;
  }
  void Throw(const std::string& path, unsigned long long vertices) const {
    if (bad_faces == 0) return;
    throw Error(path + ": " + std::to_string(bad_faces) + " face" + (bad_faces == 1 ? "" : "s") +
                " refer to vertices that do not exist (first at line " + std::to_string(first_line) + ": vertex " +
                std::to_string(first_index) + " of " + std::to_string(vertices) + ")");
  }
};

// Reads the corner indices of an OFF or ASCII PLY face line ("n i j k ..."), 0-based.
void CheckIndexedFaceLine(const std::string& path, long line_number, const std::string& line,
                          unsigned long long vertices, FaceIndexCheck* check) {
  std::istringstream fields(line);
  long long n = -1;
  if (!(fields >> n) || n < 0 || n > 1000)
    throw Error(Line(path, line_number) + ": malformed face (expected a corner count, then the corners)");
  // A face of 0 corners left OpenMesh's OFF reader reading the next line's number as a corner
  // count, which overflowed to billions of corners (found by fuzz/mesh_off).
  if (n < 3)
    throw Error(Line(path, line_number) + ": a face needs at least 3 corners (this one has " + std::to_string(n) + ")");
  bool bad = false;
  long long bad_index = 0;
  for (long long k = 0; k < n; ++k) {
    long long index = -1;
    if (!(fields >> index)) throw Error(Line(path, line_number) + ": the face has fewer corners than it says");
    if ((index < 0 || static_cast<unsigned long long>(index) >= vertices) && !bad) bad = true, bad_index = index;
  }
  if (bad) check->Add(line_number, bad_index);
}

// OpenMesh's readers can stop silently at a bad number (dropping the rest of the mesh), drop faces
// whose indices are out of range, or spin and allocate without bound on a damaged binary header,
// so facecap checks the file's structure first and names the line.
MeshFileFacts ValidateMeshFile(const std::string& path) {
  const std::string ext = Lower(std::filesystem::path(path).extension().string());
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(path + ": cannot be read (permissions?)");
  const auto size = std::filesystem::file_size(path);
  MeshFileFacts facts;
  FaceIndexCheck faces_check;
  std::string line;
  long line_number = 0;
  if (ext == ".obj") {
    unsigned long long vertices = 0;
    facts.faces_known = true;
    while (std::getline(in, line)) {
      ++line_number;
      std::istringstream fields(line);
      std::string keyword;
      fields >> keyword;
      if (keyword == "v") {
        CheckVertexLine(path, line_number, fields);
        ++vertices;
      } else if (keyword == "f") {
        // Corners "i", "i/t", "i//n", "i/t/n"; negative indices count back from the last vertex.
        ++facts.faces_declared;
        std::string corner;
        int corners = 0;
        bool bad = false;
        long long bad_index = 0;
        while (fields >> corner) {
          if (corner[0] == '#') break;
          ++corners;
          char* end = nullptr;
          errno = 0;
          const long long index = std::strtoll(corner.c_str(), &end, 10);
          if (end == corner.c_str() || (*end != '\0' && *end != '/'))
            throw Error(Line(path, line_number) + ": face corner '" + corner + "' is not a vertex index");
          const long long resolved = index < 0 ? static_cast<long long>(vertices) + index + 1 : index;
          if ((errno == ERANGE || index == 0 || resolved < 1 || static_cast<unsigned long long>(resolved) > vertices) &&
              !bad)
            bad = true, bad_index = index;
        }
        if (corners < 3) throw Error(Line(path, line_number) + ": a face needs at least 3 corners");
        if (bad) faces_check.Add(line_number, bad_index);
      }
    }
    faces_check.Throw(path, vertices);
  } else if (ext == ".off") {
    // Header: OFF, then vertex, face and edge counts; then one vertex per line, then the faces.
    unsigned long long vertices = 0, faces = 0, vertices_left = 0, faces_left = 0;
    bool header = false, magic = false;
    while (std::getline(in, line)) {
      ++line_number;
      const size_t hash = line.find('#');
      if (hash != std::string::npos) line.resize(hash);
      std::istringstream fields(line);
      std::string first;
      if (!(fields >> first)) continue;
      if (!header) {
        // The magic is [ST][C][N][4][n]OFF, alone: OpenMesh reads other spellings (and binary
        // OFF) with counts from elsewhere in the file, unchecked.
        if (!magic) {
          if (first.size() < 3 || first.compare(first.size() - 3, 3, "OFF") != 0 ||
              first.find_first_not_of("STCN4n") != first.size() - 3)
            throw Error(Line(path, line_number) + ": not an OFF header (expected 'OFF', then the counts)");
          magic = true;
          std::string next;
          if (!(fields >> next)) continue;  // counts on the next line
          if (next == "BINARY") throw Error(path + ": binary OFF is not supported (use ASCII OFF, PLY or OBJ)");
          first = next;
        }
        std::string face_token, edge_token;
        fields >> face_token >> edge_token;
        vertices = ParseCount(first, kMaxMeshVertices, Line(path, line_number), "vertex");
        faces = ParseCount(face_token, kMaxMeshFaces, Line(path, line_number), "face");
        // The edge count is part of the header (OpenMesh reads it; a missing one left it reading
        // garbage); a mesh without vertices or faces made OpenMesh's reader reserve gigabytes
        // (found by fuzz/mesh_off: "OFF 0 0").
        ParseCount(edge_token, kMaxMeshFaces * 3, Line(path, line_number), "edge");
        if (vertices == 0 || faces == 0)
          throw Error(Line(path, line_number) + ": the OFF header declares " + std::to_string(vertices) +
                      " vertices and " + std::to_string(faces) + " faces (a mesh needs both)");
        // Each vertex takes at least 6 bytes ("0 0 0\n"), each face at least 8 ("3 0 1 2\n").
        if (vertices > size / 6 || faces > size / 8)
          throw Error(path + ": truncated OFF file (the header announces " + std::to_string(vertices) +
                      " vertices and " + std::to_string(faces) + " faces)");
        header = true;
        vertices_left = vertices;
        faces_left = faces;
        facts.faces_declared = faces;
        facts.faces_known = true;
        continue;
      }
      if (vertices_left > 0) {
        std::istringstream vertex_fields(line);
        CheckVertexLine(path, line_number, vertex_fields);
        --vertices_left;
      } else if (faces_left > 0) {
        CheckIndexedFaceLine(path, line_number, line, vertices, &faces_check);
        --faces_left;
      } else {
        break;
      }
    }
    if (!header) throw Error(path + ": malformed OFF header (no vertex and face counts)");
    if (vertices_left > 0 || faces_left > 0)
      throw Error(path + ": truncated OFF file (" + std::to_string(vertices_left) + " vertices and " +
                  std::to_string(faces_left) + " faces missing)");
    faces_check.Throw(path, vertices);
  } else if (ext == ".ply") {
    bool ended = false, binary = false, format_seen = false;
    unsigned long long vertices = 0, faces = 0;
    std::vector<std::string> element_order;
    size_t header_bytes = 0;
    while (std::getline(in, line) && header_bytes < 65536) {
      ++line_number;
      header_bytes += line.size() + 1;
      if (!line.empty() && line.back() == '\r') line.pop_back();
      std::istringstream fields(line);
      std::string keyword, what, count;
      fields >> keyword;
      if (line_number == 1 && (keyword != "ply" || line != "ply"))
        throw Error(path + ": not a PLY file (no 'ply' magic)");
      // Every header line is checked against the PLY grammar: OpenMesh's reader crashes on some
      // malformed headers (a property before any element, an unknown type).
      auto bad = [&](const std::string& why) {
        throw Error(Line(path, line_number) + ": malformed PLY header (" + why + ")");
      };
      static const std::set<std::string> kTypes = {"char",  "uchar",  "short",   "ushort", "int",   "uint",
                                                   "float", "double", "int8",    "uint8",  "int16", "uint16",
                                                   "int32", "uint32", "float32", "float64"};
      if (line_number == 1 || keyword == "comment" || keyword == "obj_info") {
        // nothing more to check
      } else if (keyword == "format") {
        std::string version, extra;
        fields >> what >> version;
        if (what != "ascii" && what != "binary_little_endian" && what != "binary_big_endian")
          bad("format '" + what + "'");
        if (version != "1.0" || (fields >> extra)) bad("format version must be 1.0");
        binary = what != "ascii";
        format_seen = true;
      } else if (keyword == "property") {
        if (element_order.empty()) bad("a property before any element");
        std::string type, name, extra;
        fields >> type;
        if (type == "list") {
          std::string count_type;
          fields >> count_type >> type;
          if (!kTypes.count(count_type)) bad("list count type '" + count_type + "'");
        }
        if (!kTypes.count(type)) bad("property type '" + type + "'");
        if (!(fields >> name) || (fields >> extra)) bad("a property needs a type and a name");
      } else if (keyword != "element" && keyword != "end_header") {
        throw Error(path + ": damaged PLY header (no end_header; line " + std::to_string(line_number) +
                    " is not a header line)");
      }
      if (keyword == "element") {
        if (!format_seen) bad("an element before the format line");
        std::string extra;
        fields >> what >> count;
        if (what.empty() || (fields >> extra)) bad("an element needs a name and a count");
        const unsigned long long n = ParseCount(count, what == "face" ? kMaxMeshFaces : kMaxMeshVertices,
                                                Line(path, line_number), ("element '" + what + "'").c_str());
        if (what == "vertex") vertices = n;
        if (what == "face") faces = n;
        element_order.push_back(what);
      } else if (keyword == "end_header") {
        ended = true;
        break;
      }
    }
    if (!ended) throw Error(path + ": damaged PLY header (no end_header)");
    facts.faces_declared = faces;
    facts.faces_known = true;
    // The smallest possible body: 3 floats per vertex, a count byte + 3 indices per face (binary);
    // "0 0 0\n" and "3 0 1 2\n" (ASCII). Compared by division, so no count can overflow.
    const std::streamoff at = in.tellg();
    const std::uintmax_t body = at < 0 ? 0 : size - static_cast<std::uintmax_t>(at);
    const std::uintmax_t vertex_bytes = binary ? 12 : 6, face_bytes = binary ? 13 : 8;
    if (vertices > body / vertex_bytes || faces > (body - vertices * vertex_bytes) / face_bytes)
      throw Error(path + ": truncated PLY file (the header announces " + std::to_string(vertices) + " vertices and " +
                  std::to_string(faces) + " faces, the body holds " + std::to_string(body) + " bytes)");
    if (!binary) {
      const bool vertices_first =
          element_order.size() >= 2 && element_order[0] == "vertex" && element_order[1] == "face";
      for (unsigned long long v = 0; v < vertices && std::getline(in, line); ++v) {
        ++line_number;
        std::istringstream fields(line);
        CheckVertexLine(path, line_number, fields);
      }
      if (vertices_first) {
        for (unsigned long long f = 0; f < faces && std::getline(in, line); ++f)
          CheckIndexedFaceLine(path, ++line_number, line, vertices, &faces_check);
        faces_check.Throw(path, vertices);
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
      if (count > kMaxMeshFaces) throw Error(path + ": too many triangles (" + std::to_string(count) + ")");
    }
  } else {
    throw Error(path + ": unknown mesh format '" + ext + "' (use OBJ, PLY, OFF or STL)");
  }
  return facts;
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

  const MeshFileFacts facts = ValidateMeshFile(path);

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
        throw Error(path + ": vertex " + std::to_string(vh.idx() + 1) + " has a NaN or infinite coordinate");
    mesh.positions_mm.emplace_back(p[0], p[1], p[2]);
  }
  int polygons_split = 0;
  for (auto fh : poly.faces()) {
    std::vector<int> corners;
    for (auto vh : poly.fv_range(fh)) corners.push_back(vh.idx());
    if (corners.size() < 3) continue;
    if (corners.size() > 3) ++polygons_split;
    for (size_t k = 1; k + 1 < corners.size(); ++k) mesh.triangles.emplace_back(corners[0], corners[k], corners[k + 1]);
  }
  if (mesh.triangles.empty()) throw Error(path + ": the mesh has no faces");
  // A surface needs area: a mesh whose every face is a point or a line (all vertices at one place,
  // or on one line) has no normals, no front and nothing to deform.
  const bool has_area = std::any_of(mesh.triangles.begin(), mesh.triangles.end(), [&](const Eigen::Vector3i& t) {
    const Eigen::Vector3f& a = mesh.positions_mm[t[0]];
    return (mesh.positions_mm[t[1]] - a).cross(mesh.positions_mm[t[2]] - a).squaredNorm() > 0;
  });
  if (!has_area)
    throw Error(path + ": every face of the mesh has zero area (its vertices coincide or lie on one line)");
  // Faces OpenMesh could not add (a non-manifold edge, a repeated corner) are reported, not hidden.
  const int faces_dropped = facts.faces_known && facts.faces_declared > poly.n_faces()
                                ? static_cast<int>(facts.faces_declared - poly.n_faces())
                                : 0;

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
    report->faces_dropped = faces_dropped;
    report->bounds_mm = ComputeBounds(mesh.positions_mm);
  }
  return mesh;
}

void SaveObj(const std::vector<Eigen::Vector3f>& positions, const std::vector<Eigen::Vector3i>& triangles,
             const std::string& path) {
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
