#include "facecap/perform/corrective_layer.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <queue>

#include "facecap/core/error.h"

namespace facecap::perform {

const char* CorrectiveKindName(CorrectiveKind kind) { return kind == CorrectiveKind::kNone ? "none" : "surface"; }

std::optional<CorrectiveKind> ParseCorrectiveKind(const std::string& name) {
  if (name == "none") return CorrectiveKind::kNone;
  if (name == "surface") return CorrectiveKind::kSurface;
  return std::nullopt;
}

bool CorrectiveOptions::IsValid(std::string* error) const {
  auto fail = [&](const char* why) {
    if (error) *error = why;
    return false;
  };
  if (!(radius_mm > 0) || !std::isfinite(radius_mm)) return fail("radius_mm must be a positive number of mm");
  if (!(regularisation >= 0) || !std::isfinite(regularisation)) return fail("regularisation must be >= 0");
  if (!(bound_factor > 0) || !std::isfinite(bound_factor)) return fail("bound_factor must be > 0");
  if (!(min_muscle_weight >= 0 && min_muscle_weight <= 1)) return fail("min_muscle_weight must be in [0, 1]");
  if (!(plate_share >= 0 && plate_share <= 1)) return fail("plate_share must be in [0, 1]");
  if (!(trust_full_below >= 0) || !(trust_none_above > trust_full_below) || !std::isfinite(trust_none_above))
    return fail("trust_full_below and trust_none_above need 0 <= full < none");
  return true;
}

double CorrectiveOptions::MuscleWeight(double q) const {
  if (!(q > trust_full_below)) return 1.0;  // NaN (no motion) keeps the muscles
  if (q >= trust_none_above) return min_muscle_weight;
  const double t = (q - trust_full_below) / (trust_none_above - trust_full_below);
  return 1.0 - t * (1.0 - min_muscle_weight);
}

namespace {

using Adjacency = std::vector<std::vector<std::pair<int, float>>>;

Adjacency EdgeAdjacency(const Mesh& mesh) {
  Adjacency next(mesh.VertexCount());
  for (const auto& [a, b] : UniqueEdges(mesh.triangles)) {
    const float len = (mesh.positions_mm[a] - mesh.positions_mm[b]).norm();
    next[a].push_back({b, len});
    next[b].push_back({a, len});
  }
  return next;
}

std::vector<double> DistancesFrom(const Adjacency& next, int vertex, double max_mm) {
  std::vector<double> dist(next.size(), std::numeric_limits<double>::infinity());
  using Item = std::pair<double, int>;
  std::priority_queue<Item, std::vector<Item>, std::greater<Item>> queue;
  queue.push({dist[vertex] = 0.0, vertex});
  while (!queue.empty()) {
    const auto [d, v] = queue.top();
    queue.pop();
    if (d > dist[v]) continue;
    for (const auto& [w, len] : next[v]) {
      const double dw = d + len;
      if (dw < dist[w] && dw <= max_mm) queue.push({dist[w] = dw, w});
    }
  }
  return dist;
}

// The thin-plate spline's radial function U(r) = r^2 log r (U(0) = 0).
double PlateKernel(double r) { return r > 0 ? r * r * std::log(r) : 0.0; }

}  // namespace

std::vector<double> SurfaceDistancesFrom(const Mesh& mesh, int vertex, double max_mm) {
  if (vertex < 0 || vertex >= mesh.VertexCount())
    throw Error("surface distance: vertex " + std::to_string(vertex) + " out of range");
  return DistancesFrom(EdgeAdjacency(mesh), vertex, max_mm);
}

double CorrectiveLayer::Kernel(double d) const {
  if (!(d < radius_mm_)) return 0.0;
  const double t = d / radius_mm_, u = 1.0 - t;
  return u * u * u * u * (4.0 * t + 1.0);  // Wendland C2
}

CorrectiveLayer::CorrectiveLayer(const Mesh& rest, std::vector<int> marker_vertices, CorrectiveOptions options,
                                 double scale)
    : options_(options), vertex_count_(rest.VertexCount()), marker_vertices_(std::move(marker_vertices)) {
  std::string why;
  if (!options_.IsValid(&why)) throw Error("corrective layer: " + why);
  if (!(scale > 0) || !std::isfinite(scale)) throw Error("corrective layer: scale must be > 0");
  if (vertex_count_ == 0 || rest.triangles.empty()) throw Error("corrective layer: the mesh is empty");
  radius_mm_ = options_.radius_mm * scale;
  const int m = marker_count();
  for (int j = 0; j < m; ++j)
    if (marker_vertices_[j] >= vertex_count_ || marker_vertices_[j] < -1)
      throw Error("corrective layer: marker " + std::to_string(j) + " names vertex " +
                  std::to_string(marker_vertices_[j]) + ", the mesh has " + std::to_string(vertex_count_));
  marker_kernel_ = Eigen::MatrixXd::Identity(m, m);
  if (options_.kind == CorrectiveKind::kNone) return;
  // Per vertex, the markers within reach (built marker by marker, then turned into CSR).
  std::vector<std::vector<std::pair<int, float>>> near(vertex_count_);
  const Adjacency adjacency = EdgeAdjacency(rest);
  for (int j = 0; j < m; ++j) {
    if (marker_vertices_[j] < 0) continue;
    const std::vector<double> d = DistancesFrom(adjacency, marker_vertices_[j], radius_mm_);
    for (int v = 0; v < vertex_count_; ++v) {
      const double phi = Kernel(d[v]);
      if (phi > 0) near[v].push_back({j, static_cast<float>(phi)});
    }
    for (int k = 0; k < m; ++k)
      if (marker_vertices_[k] >= 0) marker_kernel_(k, j) = Kernel(d[marker_vertices_[k]]);
  }
  marker_kernel_ = 0.5 * (marker_kernel_ + marker_kernel_.transpose());  // Dijkstra is symmetric up to rounding
  begin_.push_back(0);
  for (int v = 0; v < vertex_count_; ++v) {
    if (near[v].empty()) continue;
    vertex_.push_back(v);
    for (const auto& [j, phi] : near[v]) {
      marker_.push_back(j);
      phi_.push_back(phi);
    }
    begin_.push_back(static_cast<int>(marker_.size()));
  }
  if (options_.plate_share == 0) return;
  // The thin plate's kernel values, computed once (the per-frame cost is then a vertices x markers product).
  int placed = 0;
  for (int j = 0; j < m; ++j)
    if (marker_vertices_[j] >= 0) centre_mm_ += rest.positions_mm[marker_vertices_[j]].cast<double>(), ++placed;
  if (placed == 0) return;
  centre_mm_ /= placed;
  double spread_sq = 0;
  for (int j = 0; j < m; ++j)
    if (marker_vertices_[j] >= 0)
      spread_sq += (rest.positions_mm[marker_vertices_[j]].cast<double>() - centre_mm_).squaredNorm();
  scale_mm_ = std::max(1e-6, std::sqrt(spread_sq / placed));
  rest_unit_.resize(vertex_count_, 3);
  for (int v = 0; v < vertex_count_; ++v)
    rest_unit_.row(v) = ((rest.positions_mm[v].cast<double>() - centre_mm_) / scale_mm_).cast<float>().transpose();
  vertex_plate_ = Eigen::MatrixXf::Zero(m, vertex_count_);
  marker_plate_ = Eigen::MatrixXd::Zero(m, m);
  for (int j = 0; j < m; ++j) {
    if (marker_vertices_[j] < 0) continue;
    const Eigen::Vector3d at = rest.positions_mm[marker_vertices_[j]].cast<double>();
    for (int v = 0; v < vertex_count_; ++v)
      vertex_plate_(j, v) =
          static_cast<float>(PlateKernel((rest.positions_mm[v].cast<double>() - at).norm() / scale_mm_));
  }
  for (int j = 0; j < m; ++j)
    for (int k = 0; k < m; ++k)
      if (marker_vertices_[j] >= 0 && marker_vertices_[k] >= 0)
        marker_plate_(k, j) = 0.5 * (vertex_plate_(j, marker_vertices_[k]) + vertex_plate_(k, marker_vertices_[j]));
}

std::vector<Eigen::Vector3f> CorrectiveLayer::Field(const std::vector<Eigen::Vector3d>& residual_mm,
                                                    const std::vector<bool>& used) const {
  const int m = marker_count();
  if (static_cast<int>(residual_mm.size()) != m || static_cast<int>(used.size()) != m)
    throw Error("corrective layer: got " + std::to_string(residual_mm.size()) + " residuals and " +
                std::to_string(used.size()) + " flags for " + std::to_string(m) + " markers");
  std::vector<Eigen::Vector3f> field(vertex_count_, Eigen::Vector3f::Zero());
  if (options_.kind == CorrectiveKind::kNone) return field;
  std::vector<int> active;
  double largest = 0;
  for (int j = 0; j < m; ++j)
    if (used[j] && marker_vertices_[j] >= 0 && residual_mm[j].allFinite()) {
      active.push_back(j);
      largest = std::max(largest, residual_mm[j].norm());
    }
  if (active.empty() || largest == 0) return field;
  // Interpolation weights: (Phi + reg I) alpha = r over the active markers.
  const int a = static_cast<int>(active.size());
  Eigen::MatrixXd K(a, a);
  Eigen::MatrixXd r(a, 3);
  for (int p = 0; p < a; ++p) {
    for (int q = 0; q < a; ++q) K(p, q) = marker_kernel_(active[p], active[q]);
    K(p, p) += options_.regularisation;
    r.row(p) = residual_mm[active[p]].transpose();
  }
  const Eigen::MatrixXd alpha_active = K.fullPivLu().solve(r);
  Eigen::MatrixXf alpha = Eigen::MatrixXf::Zero(m, 3);
  for (int p = 0; p < a; ++p) alpha.row(active[p]) = alpha_active.row(p).cast<float>();
  const float bound = static_cast<float>(options_.bound_factor * largest);
  for (size_t i = 0; i < vertex_.size(); ++i) {
    Eigen::Vector3f c = Eigen::Vector3f::Zero();
    for (int e = begin_[i]; e < begin_[i + 1]; ++e) c += phi_[e] * alpha.row(marker_[e]).transpose();
    const float len = c.norm();
    if (len > bound) c *= bound / len;
    field[vertex_[i]] = c;
  }
  return field;
}

std::vector<int> CorrectiveLayer::Active(const std::vector<Eigen::Vector3d>& vectors_mm, const std::vector<bool>& used,
                                         double* largest) const {
  std::vector<int> active;
  *largest = 0;
  for (int j = 0; j < marker_count(); ++j)
    if (used[j] && marker_vertices_[j] >= 0 && vectors_mm[j].allFinite()) {
      active.push_back(j);
      *largest = std::max(*largest, vectors_mm[j].norm());
    }
  return active;
}

bool CorrectiveLayer::SolvePlate(const std::vector<int>& active, const std::vector<Eigen::Vector3d>& motion_mm,
                                 Eigen::MatrixXf* x) const {
  const int a = static_cast<int>(active.size());
  if (a < 5 || vertex_plate_.rows() != marker_count()) return false;
  Eigen::MatrixXd P(a, 4);
  for (int p = 0; p < a; ++p) P.row(p) << 1.0, rest_unit_.row(marker_vertices_[active[p]]).cast<double>();
  if (Eigen::FullPivLU<Eigen::MatrixXd>(P).rank() < 4) return false;
  // [U + reg I, P; P^T, 0] [alpha; c] = [motion; 0] (Bookstein 1989).
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(a + 4, a + 4);
  Eigen::MatrixXd b = Eigen::MatrixXd::Zero(a + 4, 3);
  for (int p = 0; p < a; ++p) {
    for (int q = 0; q < a; ++q) A(p, q) = marker_plate_(active[p], active[q]);
    A(p, p) += options_.regularisation;
    b.row(p) = motion_mm[active[p]].transpose();
  }
  A.block(0, a, a, 4) = P;
  A.block(a, 0, 4, a) = P.transpose();
  const Eigen::FullPivLU<Eigen::MatrixXd> lu(A);
  if (!lu.isInvertible()) return false;
  const Eigen::MatrixXd coefficients = lu.solve(b);
  if (!coefficients.allFinite()) return false;
  *x = coefficients.cast<float>();
  return true;
}

std::vector<Eigen::Vector3f> CorrectiveLayer::MotionField(const std::vector<Eigen::Vector3d>& motion_mm,
                                                          const std::vector<bool>& used) const {
  const int m = marker_count();
  if (static_cast<int>(motion_mm.size()) != m || static_cast<int>(used.size()) != m)
    throw Error("corrective layer: got " + std::to_string(motion_mm.size()) + " motions and " +
                std::to_string(used.size()) + " flags for " + std::to_string(m) + " markers");
  std::vector<Eigen::Vector3f> field = Field(motion_mm, used);
  if (options_.kind == CorrectiveKind::kNone || options_.plate_share == 0) return field;
  double largest = 0;
  const std::vector<int> active = Active(motion_mm, used, &largest);
  Eigen::MatrixXf x;
  if (largest == 0 || !SolvePlate(active, motion_mm, &x)) return field;
  const int a = static_cast<int>(active.size());
  const float bound = static_cast<float>(options_.bound_factor * largest);
  const float share = static_cast<float>(options_.plate_share);
  // The kernels' part for every vertex at once: (3 x markers) x (markers x vertices), inactive markers 0.
  Eigen::Matrix<float, 3, Eigen::Dynamic> weights = Eigen::Matrix<float, 3, Eigen::Dynamic>::Zero(3, m);
  for (int p = 0; p < a; ++p) weights.col(active[p]) = x.row(p).transpose();
  const Eigen::Matrix<float, 3, Eigen::Dynamic> radial = weights * vertex_plate_;
  const Eigen::Matrix3f linear = x.block(a + 1, 0, 3, 3).transpose();
  const Eigen::Vector3f constant = x.row(a).transpose();
  for (int v = 0; v < vertex_count_; ++v) {
    const float s = plate_mask_.empty() ? share : share * plate_mask_[v];
    if (s == 0) continue;
    Eigen::Vector3f c = constant + linear * rest_unit_.row(v).transpose() + radial.col(v);
    const float len = c.norm();
    if (len > bound) c *= bound / len;
    field[v] = s * c + (1.0f - s) * field[v];
  }
  return field;
}

void CorrectiveLayer::SetPlateMask(std::vector<float> mask) {
  if (!mask.empty() && static_cast<int>(mask.size()) != vertex_count_)
    throw Error("corrective layer: a plate mask of " + std::to_string(mask.size()) + " values for " +
                std::to_string(vertex_count_) + " vertices");
  for (float& w : mask) w = std::isfinite(w) ? std::clamp(w, 0.0f, 1.0f) : 0.0f;
  plate_mask_ = std::move(mask);
}

void CorrectiveLayer::Apply(const std::vector<Eigen::Vector3d>& residual_mm, const std::vector<bool>& used,
                            std::vector<Eigen::Vector3f>* positions_mm) const {
  if (static_cast<int>(positions_mm->size()) != vertex_count_)
    throw Error("corrective layer: " + std::to_string(positions_mm->size()) + " positions for a mesh of " +
                std::to_string(vertex_count_) + " vertices");
  if (options_.kind == CorrectiveKind::kNone) return;
  const std::vector<Eigen::Vector3f> field = Field(residual_mm, used);
  for (int v : vertex_) (*positions_mm)[v] += field[v];
}

}  // namespace facecap::perform
