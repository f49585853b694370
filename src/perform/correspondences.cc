#include "facecap/perform/correspondences.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <set>

#include "facecap/core/error.h"
#include "facecap/core/json_file.h"

namespace facecap::perform {

Correspondences::Correspondences(std::vector<std::string> marker_names)
    : names_(std::move(marker_names)), vertex_(names_.size(), -1) {}

namespace {
void CheckMarker(int marker, int count) {
  if (marker < 0 || marker >= count)
    throw Error("correspondences: marker index " + std::to_string(marker) + " out of range (0.." +
                std::to_string(count - 1) + ")");
}
}  // namespace

std::optional<int> Correspondences::VertexOf(int marker) const {
  CheckMarker(marker, marker_count());
  if (vertex_[marker] < 0) return std::nullopt;
  return vertex_[marker];
}

std::optional<int> Correspondences::Set(int marker, int vertex) {
  CheckMarker(marker, marker_count());
  if (vertex < 0)
    throw Error("correspondences: vertex " + std::to_string(vertex) + " for marker '" + names_[marker] +
                "' is negative");
  std::optional<int> displaced;
  for (int i = 0; i < marker_count(); ++i)
    if (i != marker && vertex_[i] == vertex) {
      vertex_[i] = -1;
      displaced = i;
    }
  vertex_[marker] = vertex;
  return displaced;
}

void Correspondences::Clear(int marker) {
  CheckMarker(marker, marker_count());
  vertex_[marker] = -1;
}

void Correspondences::ClearAll() { std::fill(vertex_.begin(), vertex_.end(), -1); }

int Correspondences::AssignedCount() const {
  return static_cast<int>(std::count_if(vertex_.begin(), vertex_.end(), [](int v) { return v >= 0; }));
}

std::vector<std::pair<int, int>> Correspondences::Pairs() const {
  std::vector<std::pair<int, int>> p;
  for (int i = 0; i < marker_count(); ++i)
    if (vertex_[i] >= 0) p.emplace_back(i, vertex_[i]);
  return p;
}

void Correspondences::CheckAgainstMesh(int vertex_count, const std::string& where) const {
  for (int i = 0; i < marker_count(); ++i)
    if (vertex_[i] >= vertex_count)
      throw Error(where + ": marker '" + names_[i] + "' is paired with vertex " + std::to_string(vertex_[i]) +
                  " but the mesh has " + std::to_string(vertex_count) + " vertices");
}

nlohmann::json Correspondences::ToJson() const {
  nlohmann::json markers = nlohmann::json::array();
  for (int i = 0; i < marker_count(); ++i) {
    nlohmann::json m;
    m["name"] = names_[i];
    m["vertex"] = vertex_[i] >= 0 ? nlohmann::json(vertex_[i]) : nlohmann::json(nullptr);
    markers.push_back(m);
  }
  return {{"markers", markers}};
}

Correspondences Correspondences::FromJson(const nlohmann::json& j, const std::string& where) {
  if (!j.is_object() || !j.contains("markers") || !j["markers"].is_array())
    throw Error(where + ".markers: missing or not an array");
  Correspondences c;
  std::set<std::string> seen;
  const auto& arr = j["markers"];
  for (size_t i = 0; i < arr.size(); ++i) {
    const std::string at = where + ".markers[" + std::to_string(i) + "]";
    if (!arr[i].is_object()) throw Error(at + ": expected an object");
    if (!arr[i].contains("name") || !arr[i]["name"].is_string() || arr[i]["name"].get<std::string>().empty())
      throw Error(at + ".name: missing or not a non-empty string");
    const std::string name = arr[i]["name"].get<std::string>();
    if (!seen.insert(name).second) throw Error(at + ".name: duplicate marker '" + name + "'");
    int vertex = -1;
    if (arr[i].contains("vertex") && !arr[i]["vertex"].is_null()) {
      if (!arr[i]["vertex"].is_number_integer()) throw Error(at + ".vertex: must be a non-negative integer or null");
      vertex = JsonInt(arr[i]["vertex"], at + ".vertex", 0);
    }
    c.names_.push_back(name);
    c.vertex_.push_back(vertex);
  }
  std::set<int> used;
  for (size_t i = 0; i < c.vertex_.size(); ++i)
    if (c.vertex_[i] >= 0 && !used.insert(c.vertex_[i]).second)
      throw Error(where + ".markers[" + std::to_string(i) + "].vertex: vertex " + std::to_string(c.vertex_[i]) +
                  " is already paired with another marker");
  return c;
}

bool SuggestOptions::IsValid(std::string* error) const {
  (void)error;
  return true;
}

namespace {

struct Similarity {
  double scale = 1;
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d t = Eigen::Vector3d::Zero();
  Eigen::Vector3d operator*(const Eigen::Vector3d& x) const { return scale * (R * x) + t; }
};

// Umeyama 1991 similarity dst ~ s R src + t; nullopt for (nearly) collinear points.
std::optional<Similarity> FitSimilarity(const std::vector<Eigen::Vector3d>& src,
                                        const std::vector<Eigen::Vector3d>& dst) {
  const int n = static_cast<int>(src.size());
  if (n < 3) return std::nullopt;
  Eigen::Matrix3Xd a(3, n), b(3, n);
  for (int i = 0; i < n; ++i) {
    a.col(i) = src[i];
    b.col(i) = dst[i];
  }
  const Eigen::Vector3d ca = a.rowwise().mean();
  Eigen::JacobiSVD<Eigen::Matrix3Xd> svd(a.colwise() - ca);
  const auto& sv = svd.singularValues();
  if (!(sv(0) > 0) || sv(1) < 1e-6 * sv(0)) return std::nullopt;
  const Eigen::Matrix4d T = Eigen::umeyama(a, b, true);
  Similarity s;
  const Eigen::Matrix3d sR = T.topLeftCorner<3, 3>();
  s.scale = std::cbrt(sR.determinant());
  s.R = sR / s.scale;
  s.t = T.topRightCorner<3, 1>();
  return s;
}

}  // namespace

CorrespondenceSuggestion SuggestCorrespondences(const std::vector<std::string>& marker_names,
                                                const std::vector<Eigen::Vector3d>& neutral_in_head_mm,
                                                const std::vector<Eigen::Vector3d>& canonical_in_mesh_mm,
                                                const std::vector<int>& anchor_indices,
                                                const std::vector<Eigen::Vector3f>& mesh_positions_mm,
                                                const std::vector<int>& candidate_vertices,
                                                const SuggestOptions& options) {
  std::string why;
  if (!options.IsValid(&why)) throw Error("auto-suggest options: " + why);
  const int n = static_cast<int>(marker_names.size());
  if (neutral_in_head_mm.size() != marker_names.size() || canonical_in_mesh_mm.size() != marker_names.size())
    throw Error("auto-suggest: " + std::to_string(n) + " markers but " + std::to_string(neutral_in_head_mm.size()) +
                " neutral positions and " + std::to_string(canonical_in_mesh_mm.size()) + " canonical positions");
  if (mesh_positions_mm.empty()) throw Error("auto-suggest: the mesh has no vertices");
  std::vector<int> candidates = candidate_vertices;
  if (candidates.empty()) {
    candidates.resize(mesh_positions_mm.size());
    std::iota(candidates.begin(), candidates.end(), 0);
  }
  for (int v : candidates)
    if (v < 0 || v >= static_cast<int>(mesh_positions_mm.size()))
      throw Error("auto-suggest: candidate vertex " + std::to_string(v) + " is not a mesh vertex");

  std::vector<Eigen::Vector3d> src, dst;
  for (int a : anchor_indices) {
    if (a < 0 || a >= n) throw Error("auto-suggest: anchor index " + std::to_string(a) + " out of range");
    if (!neutral_in_head_mm[a].allFinite() || !canonical_in_mesh_mm[a].allFinite()) continue;
    src.push_back(neutral_in_head_mm[a]);
    dst.push_back(canonical_in_mesh_mm[a]);
  }
  if (src.size() < 3)
    throw Error("auto-suggest: needs at least 3 anchors with a neutral position, has " + std::to_string(src.size()));
  auto sim = FitSimilarity(src, dst);
  if (!sim) throw Error("auto-suggest: the anchors are collinear; the alignment is undetermined");

  CorrespondenceSuggestion out;
  double anchor_sq = 0;
  for (size_t k = 0; k < src.size(); ++k) anchor_sq += (*sim * src[k] - dst[k]).squaredNorm();
  out.anchor_rms_mm = std::sqrt(anchor_sq / src.size());

  auto assign = [&](const Similarity& s, std::vector<int>* vertex, std::vector<double>* dist) {
    vertex->assign(n, -1);
    dist->assign(n, std::numeric_limits<double>::quiet_NaN());
    // Per marker, candidates by distance; markers with the closest best match choose first.
    std::vector<std::vector<std::pair<double, int>>> ranked(n);
    std::vector<int> order;
    for (int i = 0; i < n; ++i) {
      if (!neutral_in_head_mm[i].allFinite()) continue;
      const Eigen::Vector3f p = (s * neutral_in_head_mm[i]).cast<float>();
      auto& r = ranked[i];
      r.reserve(candidates.size());
      for (int v : candidates) r.emplace_back((mesh_positions_mm[v] - p).norm(), v);
      const size_t keep = std::min<size_t>(r.size(), static_cast<size_t>(n) + 1);
      std::partial_sort(r.begin(), r.begin() + keep, r.end());
      r.resize(keep);
      order.push_back(i);
    }
    std::sort(order.begin(), order.end(), [&](int a, int b) { return ranked[a][0].first < ranked[b][0].first; });
    std::set<int> taken;
    for (int i : order) {
      for (const auto& [d, v] : ranked[i]) {
        if (taken.count(v)) continue;
        (*vertex)[i] = v;
        (*dist)[i] = d;
        taken.insert(v);
        break;
      }
    }
  };

  // Refine on every marker's canonical position (the layout places them all): more points
  // average out the canonical positions' errors. Snapping to nearest vertices and refitting (ICP)
  // is not used: on a smooth face the markers would slide and the scale drift.
  if (options.fit_all_markers) {
    std::vector<Eigen::Vector3d> s2, d2;
    for (int i = 0; i < n; ++i)
      if (neutral_in_head_mm[i].allFinite() && canonical_in_mesh_mm[i].allFinite()) {
        s2.push_back(neutral_in_head_mm[i]);
        d2.push_back(canonical_in_mesh_mm[i]);
      }
    if (auto refined = FitSimilarity(s2, d2)) *sim = *refined;
  }
  std::vector<int> vertex;
  std::vector<double> dist;
  assign(*sim, &vertex, &dist);

  out.correspondences = Correspondences(marker_names);
  double sq = 0;
  int count = 0;
  for (int i = 0; i < n; ++i)
    if (vertex[i] >= 0) {
      out.correspondences.Set(i, vertex[i]);
      sq += dist[i] * dist[i];
      ++count;
    }
  out.distance_mm = dist;
  out.rms_distance_mm = count ? std::sqrt(sq / count) : 0.0;
  out.scale = sim->scale;
  out.R = sim->R;
  out.t_mm = sim->t;
  return out;
}

}  // namespace facecap::perform
