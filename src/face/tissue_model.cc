#include "facecap/face/tissue_model.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#if defined(__SSE__)
#include <immintrin.h>
#endif

#include "facecap/core/error.h"
#include "facecap/face/muscle_models.h"
#include "tissue_area_law.h"
#include "tissue_spring_law.h"

namespace facecap::face {
namespace {

// Correctly rounded square roots of a packet (Eigen's sqrt() on float packets is an rsqrt
// approximation under EIGEN_FAST_MATH, which would leave the springs' rest lengths a few ulp off).
template <int N>
Eigen::Array<float, N, 1> ExactSqrt(const Eigen::Array<float, N, 1>& x) {
  Eigen::Array<float, N, 1> r;
#if defined(__SSE__)
  static_assert(N % 4 == 0, "packets of 4");
  for (int i = 0; i < N; i += 4) _mm_storeu_ps(r.data() + i, _mm_sqrt_ps(_mm_loadu_ps(x.data() + i)));
#else
  for (int i = 0; i < N; ++i) r[i] = std::sqrt(x[i]);
#endif
  return r;
}

constexpr float kNeedleAreaRatio = 0.02f;  // rest area / longest edge^2 below which a triangle has no area term

// Signed volume (x6) of a tetrahedron and its gradient.
inline float Tet6(const Eigen::Vector3f& p0, const Eigen::Vector3f& p1, const Eigen::Vector3f& p2,
                  const Eigen::Vector3f& p3) {
  return (p1 - p0).dot((p2 - p0).cross(p3 - p0));
}
inline void AddTet6Gradient(const Eigen::Vector3f& p0, const Eigen::Vector3f& p1, const Eigen::Vector3f& p2,
                            const Eigen::Vector3f& p3, Eigen::Vector3f* g0, Eigen::Vector3f* g1, Eigen::Vector3f* g2,
                            Eigen::Vector3f* g3) {
  const Eigen::Vector3f e1 = p1 - p0, e2 = p2 - p0, e3 = p3 - p0;
  const Eigen::Vector3f d1 = e2.cross(e3), d2 = e3.cross(e1), d3 = e1.cross(e2);
  *g1 += d1;
  *g2 += d2;
  *g3 += d3;
  *g0 -= d1 + d2 + d3;
}

// Per-vertex fascia depth (mm): `depth` beneath each free vertex along its inward normal, except
// where the skin curves more tightly than that (lips, mouth slit, nostrils, eyelids, the chin): there
// a 3 mm offset surface turns inside out (255 inverted fascia triangles on the default face). The
// depth of every vertex of a fascia triangle whose signed area ratio along the rest normal is below
// kMinFasciaAreaRatio is shrunk by 3/4, until none is left (or the depths reach 1/16 of `depth`).
std::vector<float> UntangledFasciaDepths(const Mesh& mesh, const std::vector<Eigen::Vector3f>& normals,
                                         const std::vector<int>& node_of_vertex, float depth) {
  constexpr float kMinFasciaAreaRatio = 0.25f;
  const auto& r = mesh.positions_mm;
  std::vector<float> d(mesh.VertexCount(), depth);
  for (int pass = 0; pass < 12; ++pass) {
    std::vector<char> shrink(d.size(), 0);
    bool any = false;
    for (const Eigen::Vector3i& t : mesh.triangles) {
      if (node_of_vertex[t[0]] < 0 || node_of_vertex[t[1]] < 0 || node_of_vertex[t[2]] < 0) continue;
      const Eigen::Vector3f n0 = (r[t[1]] - r[t[0]]).cross(r[t[2]] - r[t[0]]);
      auto at = [&](int v) -> Eigen::Vector3f { return r[v] - d[v] * normals[v]; };
      const Eigen::Vector3f a = at(t[0]);
      if ((at(t[1]) - a).cross(at(t[2]) - a).dot(n0) >= kMinFasciaAreaRatio * n0.squaredNorm()) continue;
      for (int j = 0; j < 3; ++j) shrink[t[j]] = 1;
      any = true;
    }
    if (!any) break;
    for (size_t v = 0; v < d.size(); ++v)
      if (shrink[v]) d[v] = std::max(0.75f * d[v], depth / 16.0f);
  }
  return d;
}

}  // namespace

// The prism (top a b c over bottom A B C) as tetrahedra (A B C a), (B C a b), (C a b c): a
// polynomial volume, exact for an untwisted prism; positive when the epidermis lies outside.
double TissueModel::PrismVolume(const std::vector<Eigen::Vector3f>& x, const Prism& p) const {
  const int f = static_cast<int>(free_vertices_.size());
  const Eigen::Vector3f &a = x[p.top[0]], &b = x[p.top[1]], &c = x[p.top[2]];
  const Eigen::Vector3f &A = x[f + p.top[0]], &B = x[f + p.top[1]], &C = x[f + p.top[2]];
  return (Tet6(A, B, C, a) + Tet6(B, C, a, b) + Tet6(C, a, b, c)) / 6.0;
}

// dV/dx of PrismVolume: g[0..2] the top (epidermis) nodes, g[3..5] the bottom (fascia) nodes.
double TissueModel::PrismGradient(const std::vector<Eigen::Vector3f>& x, const Prism& p,
                                  std::array<Eigen::Vector3f, 6>* g) const {
  const int f = static_cast<int>(free_vertices_.size());
  const Eigen::Vector3f &a = x[p.top[0]], &b = x[p.top[1]], &c = x[p.top[2]];
  const Eigen::Vector3f &A = x[f + p.top[0]], &B = x[f + p.top[1]], &C = x[f + p.top[2]];
  auto& q = *g;
  for (auto& v : q) v.setZero();
  AddTet6Gradient(A, B, C, a, &q[3], &q[4], &q[5], &q[0]);
  AddTet6Gradient(B, C, a, b, &q[4], &q[5], &q[0], &q[1]);
  AddTet6Gradient(C, a, b, c, &q[5], &q[0], &q[1], &q[2]);
  for (auto& v : q) v /= 6.0f;
  // e1 . (e2 x e3) of each tetrahedron from its p1 gradient row (same products as PrismVolume).
  return (Tet6(A, B, C, a) + Tet6(B, C, a, b) + Tet6(C, a, b, c)) / 6.0;
}

void TissueOptions::Check() const {
  auto positive = [](double v, const char* name) {
    if (!(v > 0) || !std::isfinite(v)) throw Error(std::string("tissue options: '") + name + "' must be > 0");
  };
  positive(fascia_depth_mm, "fascia_depth_mm");
  positive(node_mass, "node_mass");
  positive(k_epidermis, "k_epidermis");
  positive(k_fascia, "k_fascia");
  positive(k_dermis, "k_dermis");
  positive(k_fascia_skull, "k_fascia_skull");
  positive(frame_dt_s, "frame_dt_s");
  positive(biphasic_factor, "biphasic_factor");
  positive(biphasic_strain, "biphasic_strain");
  if (!(skull_depth_mm > fascia_depth_mm))
    throw Error("tissue options: 'skull_depth_mm' must exceed 'fascia_depth_mm'");
  if (!(k_bend >= 0)) throw Error("tissue options: 'k_bend' must be >= 0");
  if (!(k_volume >= 0)) throw Error("tissue options: 'k_volume' must be >= 0");
  if (!(k_area >= 0)) throw Error("tissue options: 'k_area' must be >= 0");
  if (!(k_smooth >= 0)) throw Error("tissue options: 'k_smooth' must be >= 0");
  if (!(area_floor >= 0 && area_floor < 1)) throw Error("tissue options: 'area_floor' must be in [0, 1)");
  if (!(k_dermis_offset >= 0)) throw Error("tissue options: 'k_dermis_offset' must be >= 0");
  if (!(k_dermis_shear >= 0)) throw Error("tissue options: 'k_dermis_shear' must be >= 0");
  if (!(muscle_gain >= 0)) throw Error("tissue options: 'muscle_gain' must be >= 0");
  if (!(damping_per_s > 0)) throw Error("tissue options: 'damping_per_s' must be > 0 (so motion settles)");
  if (!(safety > 0 && safety < 1)) throw Error("tissue options: 'safety' must be in (0, 1)");
  if (!(compression_yield >= 0 && compression_yield < 1e3))
    throw Error("tissue options: 'compression_yield' must be >= 0");
  if (settle_after_frames < 0) throw Error("tissue options: 'settle_after_frames' must be >= 0");
  if (settle_work_per_frame < 1) throw Error("tissue options: 'settle_work_per_frame' must be >= 1");
  if (settle_cg_iterations < 1) throw Error("tissue options: 'settle_cg_iterations' must be >= 1");
  if (!(settle_tolerance > 0)) throw Error("tissue options: 'settle_tolerance' must be > 0");
  if (!(settle_cg_tolerance > 0 && settle_cg_tolerance < 1))
    throw Error("tissue options: 'settle_cg_tolerance' must be in (0, 1)");
  if (!(settle_max_step_mm > 0)) throw Error("tissue options: 'settle_max_step_mm' must be > 0");
}

TissueModel::TissueModel(const FaceModel& model, const TissueOptions& options) : model_(model), options_(options) {
  options_.Check();
  const Mesh& mesh = model.rest();
  vertex_count_ = mesh.VertexCount();
  const std::vector<Eigen::Vector3f> normals = ComputeVertexNormals(mesh);
  node_of_vertex_.assign(vertex_count_, -1);
  const std::vector<int>& node_of_vertex = node_of_vertex_;
  for (int v = 0; v < vertex_count_; ++v)
    if (!IsStatic(model.rig(), mesh.positions_mm[v])) {
      node_of_vertex_[v] = static_cast<int>(free_vertices_.size());
      free_vertices_.push_back(v);
    }
  const int f = static_cast<int>(free_vertices_.size());
  for (int i = 0; i < f; ++i)
    if (model.JawWeights()[free_vertices_[i]] != 0.0f) jaw_skull_.push_back(i);
  pos_.resize(2 * f);
  skull_rest_.resize(f);
  const std::vector<float> depth_mm =
      UntangledFasciaDepths(mesh, normals, node_of_vertex_, static_cast<float>(options_.fascia_depth_mm));
  for (int i = 0; i < f; ++i) {
    const int v = free_vertices_[i];
    pos_[i] = mesh.positions_mm[v];
    pos_[f + i] = mesh.positions_mm[v] - depth_mm[v] * normals[v];
    // The fascia's anchor on the skull: where the fascia node rests, carried by the skull (and jaw).
    skull_rest_[i] = pos_[f + i];
  }
  skull_ = skull_rest_;
  // yield: the compression yield length as a fraction of the rest length (0: linear compression).
  auto add = [&](int a, int b, double k, double yield = 0.0) {
    // (the same float expression as the force pass's packets, so every spring is exactly at rest)
    const Eigen::Vector3f d = pos_[b] - pos_[a];
    const float rest = std::sqrt(d.x() * d.x() + d.y() * d.y() + d.z() * d.z());
    springs_.push_back(
        {a, b, rest, static_cast<float>(k), yield > 0 && rest > 0 ? 1.0f / (static_cast<float>(yield) * rest) : 0.0f});
  };
  const double sheet_yield = options_.compression_yield;
  for (const auto& [a, b] : UniqueEdges(mesh.triangles)) {
    const int na = node_of_vertex[a], nb = node_of_vertex[b];
    if (na < 0 || nb < 0) continue;
    add(na, nb, options_.k_epidermis, sheet_yield);
    add(f + na, f + nb, options_.k_fascia, sheet_yield);
    if (options_.k_dermis_shear > 0) {
      add(na, f + nb, options_.k_dermis_shear, sheet_yield);
      add(nb, f + na, options_.k_dermis_shear, sheet_yield);
    }
  }
  // Bending: a spring across each interior edge, between its two triangles' opposite vertices, in
  // the epidermis (resists folding where compressed skin would otherwise buckle).
  if (options_.k_bend > 0) {
    std::map<std::pair<int, int>, int> opposite;  // edge (lo, hi) -> first opposite vertex
    for (const Eigen::Vector3i& t : mesh.triangles)
      for (int e = 0; e < 3; ++e) {
        const int a = t[e], b = t[(e + 1) % 3], c = t[(e + 2) % 3];
        const auto key = std::minmax(a, b);
        auto [it, inserted] = opposite.emplace(std::make_pair(key.first, key.second), c);
        if (inserted) continue;
        const int nc = node_of_vertex[it->second], nd = node_of_vertex[c];
        if (nc < 0 || nd < 0 || nc == nd || node_of_vertex[a] < 0 || node_of_vertex[b] < 0) continue;
        add(nc, nd, options_.k_bend);  // (the fascia cannot fold: its skull anchor holds it)
      }
  }
  // Volume preservation: one prism per triangle whose corners are all free.
  if (options_.k_volume > 0)
    for (const Eigen::Vector3i& t : mesh.triangles) {
      const int a = node_of_vertex[t[0]], b = node_of_vertex[t[1]], c = node_of_vertex[t[2]];
      if (a < 0 || b < 0 || c < 0) continue;
      // kappa = k_volume / |grad V|^2 at rest: the stiffness along the volume gradient is k_volume,
      // whatever the triangle's size or shape.
      Prism p{{a, b, c}, 0.0, 0.0f};
      std::array<Eigen::Vector3f, 6> g;
      PrismGradient(pos_, p, &g);
      double g2 = 0;
      for (const auto& gi : g) g2 += gi.squaredNorm();
      if (!(g2 > 1e-12)) continue;
      p.k = static_cast<float>(options_.k_volume / g2);
      p.rest_volume = PrismVolume(pos_, p);
      prisms_.push_back(p);
    }
  // In-plane area/orientation: one term per epidermis triangle whose corners are all free, except
  // needles (area < 2 % of the longest edge squared: the eye corners' zero-area seam triangles),
  // whose rest normal is undefined and whose stiffness ~ edge^2 / area would be unbounded.
  if (options_.k_area > 0)
    for (const Eigen::Vector3i& t : mesh.triangles) {
      const int a = node_of_vertex[t[0]], b = node_of_vertex[t[1]], c = node_of_vertex[t[2]];
      if (a < 0 || b < 0 || c < 0) continue;
      const Eigen::Vector3f n = (pos_[b] - pos_[a]).cross(pos_[c] - pos_[a]);
      const float area = 0.5f * n.norm();
      const float longest2 = std::max(
          {(pos_[b] - pos_[a]).squaredNorm(), (pos_[c] - pos_[b]).squaredNorm(), (pos_[a] - pos_[c]).squaredNorm()});
      if (!(area >= kNeedleAreaRatio * longest2)) continue;
      // k = k_area / |ds/dx|^2 at rest (|ds/dx|^2 = sum of squared edges / (2 A0)^2): the stiffness
      // along the area gradient is k_area whatever the triangle's size or shape (as for the prisms).
      const float g2 =
          ((pos_[b] - pos_[a]).squaredNorm() + (pos_[c] - pos_[b]).squaredNorm() + (pos_[a] - pos_[c]).squaredNorm()) /
          (4.0f * area * area);
      triangles_.push_back({{a, b, c}, n / (4.0f * area * area), static_cast<float>(options_.k_area) / g2});
    }
  // Linearised bending (thin plate, Terzopoulos et al. 1987: E = k/2 sum |Laplacian of u|^2 on the
  // displacement u from the skin's rest shape carried by the skull): quadratic, exact Hessian, zero for
  // any smooth (rigid or jaw-carried) motion, large for a crease. Umbrella weights 1 / degree.
  {
    std::vector<std::vector<int>> neighbours(vertex_count_);
    for (const auto& [a, b] : UniqueEdges(mesh.triangles)) neighbours[a].push_back(b), neighbours[b].push_back(a);
    smooth_offset_.assign(1, 0);
    smooth_diagonal_.assign(f, 0.0f);
    for (int i = 0; i < f; ++i) {
      const auto& nb = neighbours[free_vertices_[i]];
      smooth_weight_.push_back(nb.empty() ? 0.0f : 1.0f / static_cast<float>(nb.size()));
      smooth_diagonal_[i] += 1.0f;
      for (const int v : nb)
        if (node_of_vertex[v] >= 0) {
          smooth_neighbour_.push_back(node_of_vertex[v]);
          smooth_diagonal_[node_of_vertex[v]] += smooth_weight_[i] * smooth_weight_[i];
        }
      smooth_offset_.push_back(static_cast<int>(smooth_neighbour_.size()));
    }
    skin_reference_.assign(pos_.begin(), pos_.begin() + f);
  }
  for (int i = 0; i < f; ++i) {
    add(i, f + i, options_.k_dermis);
    skull_springs_.push_back({f + i, i, 0.0f, static_cast<float>(options_.k_fascia_skull), 0.0f});
  }
  // Stability: symplectic Euler needs dt < 2 / omega_max; omega_max^2 <= max_i 2 sum_j k_ij / m
  // (Gershgorin on the stiffness matrix), with every spring at its stiffened (biphasic) value.
  std::vector<double> k_sum(2 * f, 0.0);
  const double stiff = std::max(1.0, options_.biphasic_factor);
  for (const Spring& s : springs_) k_sum[s.a] += s.k * stiff, k_sum[s.b] += s.k * stiff;
  for (const Spring& s : skull_springs_) k_sum[s.a] += s.k;
  for (int i = 0; i < f; ++i)
    k_sum[i] += 2.0 * options_.k_dermis_offset, k_sum[f + i] += 2.0 * options_.k_dermis_offset;
  // Volume term: Hessian ~ kappa g g^T (Gauss-Newton part), row sums kappa |g_i| sum_j |g_j|; the
  // gradients are taken at rest and doubled (areas may grow 4x before the bound is exceeded).
  for (const Prism& p : prisms_) {
    std::array<Eigen::Vector3f, 6> g;
    PrismGradient(pos_, p, &g);
    double sum = 0;
    for (const auto& gi : g) sum += 2.0 * gi.norm();
    for (int j = 0; j < 6; ++j) k_sum[j < 3 ? p.top[j] : f + p.top[j - 3]] += p.k * 2.0 * g[j].norm() * sum;
  }
  // Area term: Hessian k g g^T, the same row-sum bound with the rest gradients: it acts only once the
  // triangle's area has shrunk below area_floor of its rest, when its edges (g = w x edge) have shrunk too.
  for (const SkinTriangle& t : triangles_) {
    const Eigen::Vector3f &a = pos_[t.node[0]], &b = pos_[t.node[1]], &c = pos_[t.node[2]];
    const double g[3] = {t.w.cross(c - b).norm(), t.w.cross(a - c).norm(), t.w.cross(b - a).norm()};
    for (int j = 0; j < 3; ++j) k_sum[t.node[j]] += t.k * g[j] * (g[0] + g[1] + g[2]);
  }
  // Smoothness: row sums of |L^T L| <= sum over the rows v touching i of |L_vi| sum_j |L_vj|.
  if (options_.k_smooth > 0)
    for (int i = 0; i < f; ++i) {
      const float w = smooth_weight_[i];
      const double row = 1.0 + w * (smooth_offset_[i + 1] - smooth_offset_[i]);  // sum_j |L_ij|
      k_sum[i] += options_.k_smooth * row;
      for (int e = smooth_offset_[i]; e < smooth_offset_[i + 1]; ++e)
        k_sum[smooth_neighbour_[e]] += options_.k_smooth * w * row;
    }
  const double k_max = *std::max_element(k_sum.begin(), k_sum.end());
  const double omega_max = std::sqrt(2.0 * k_max / options_.node_mass);
  const double dt_limit = options_.safety * 2.0 / omega_max;
  substeps_ = std::max(1, static_cast<int>(std::ceil(options_.frame_dt_s / dt_limit)));
  dt_ = options_.frame_dt_s / substeps_;
  muscle_force_.assign(f, Eigen::Vector3f::Zero());
  Reset();
}

void TissueModel::Reset() {
  const Mesh& mesh = model_.rest();
  const int f = static_cast<int>(free_vertices_.size());
  for (int i = 0; i < f; ++i) pos_[i] = mesh.positions_mm[free_vertices_[i]];
  // The fascia rests where its skull anchor rests (the constructor's positions), so rest is equilibrium.
  for (int i = 0; i < f; ++i) pos_[f + i] = skull_rest_[i];
  vel_.assign(pos_.size(), Eigen::Vector3f::Zero());
  skull_ = skull_rest_;
  skin_reference_.assign(pos_.begin(), pos_.begin() + f);
  dofs_ = model_.RestDofs();
  std::fill(muscle_force_.begin(), muscle_force_.end(), Eigen::Vector3f::Zero());
  epidermis_ = mesh.positions_mm;
  force_valid_ = false;
  settle_.phase = SettlePhase::kOff;
  held_frames_ = 0;
}

void TissueModel::SetDofs(const std::vector<double>& dofs) {
  std::vector<double> clamped = model_.ClampDofs(dofs);
  if (clamped == dofs_) return;  // still held: the loads, and the settle's progress, stand
  const bool jaw_moved = clamped[model_.JawDof()] != dofs_[model_.JawDof()];
  dofs_ = std::move(clamped);
  held_frames_ = 0;
  settle_.phase = SettlePhase::kOff;
  // The muscle and anchor forces are affine in the loads, so the forces at pos_ (if held) are
  // updated by the change of the loads instead of a new force pass: F += dF_muscle + k (dskull).
  const int f = static_cast<int>(free_vertices_.size());
  if (force_valid_) previous_load_ = muscle_force_;
  std::fill(muscle_force_.begin(), muscle_force_.end(), Eigen::Vector3f::Zero());
  const float gain = static_cast<float>(options_.muscle_gain * options_.k_fascia_skull);
  for (int k = 0; k < model_.JawDof(); ++k) {
    if (dofs_[k] == 0.0) continue;
    const auto& ids = model_.AffectedVertices(k);
    const auto& d = model_.UnitDisplacements(k);
    const float c = gain * static_cast<float>(dofs_[k]);
    for (size_t i = 0; i < ids.size(); ++i) {
      const int n = node_of_vertex_[ids[i]];
      if (n >= 0) muscle_force_[n] += c * d[i];
    }
  }
  if (force_valid_)
    for (int i = 0; i < f; ++i) force_[f + i] += muscle_force_[i] - previous_load_[i];
  if (jaw_moved) UpdateSkull();  // (adjusts force_ by the anchors' move when it is valid)
}

void TissueModel::UpdateSkull() {
  // The skull anchors and the skin's reference shape move with the jaw (FaceModel::JawMove, as the
  // geometric mode); held forces are adjusted by the change (both terms are linear in them).
  const double angle = dofs_[model_.JawDof()];
  const int f = static_cast<int>(free_vertices_.size());
  const bool smooth = options_.k_smooth > 0;
  const float k_offset = static_cast<float>(options_.k_dermis_offset);
  std::vector<Eigen::Vector3f> reference_change;
  if (force_valid_ && smooth) reference_change.assign(f, Eigen::Vector3f::Zero());
  for (const int i : jaw_skull_) {
    const double phi = angle * model_.JawWeights()[free_vertices_[i]];
    const Eigen::Vector3f moved = phi == 0.0 ? skull_rest_[i] : model_.JawMove(skull_rest_[i], phi);
    const Eigen::Vector3f& rest = model_.rest().positions_mm[free_vertices_[i]];
    const Eigen::Vector3f skin = phi == 0.0 ? rest : model_.JawMove(rest, phi);
    if (force_valid_) {
      force_[f + i] += skull_springs_[i].k * (moved - skull_[i]);
      const Eigen::Vector3f offset_change = k_offset * ((skin - moved) - (skin_reference_[i] - skull_[i]));
      force_[i] += offset_change;
      force_[f + i] -= offset_change;
      if (smooth) reference_change[i] = skin - skin_reference_[i];
    }
    skull_[i] = moved;
    skin_reference_[i] = skin;
  }
  // F = -k L^T L (x - X): a reference change dX adds k L^T L dX.
  if (force_valid_ && smooth) AddSmoothness(reference_change, static_cast<float>(options_.k_smooth), &force_);
}

void TissueModel::ComputeForces(const std::vector<Eigen::Vector3f>& x, std::vector<Eigen::Vector3f>* force) const {
  const int f = static_cast<int>(free_vertices_.size());
  std::vector<Eigen::Vector3f>& out = *force;
  out.resize(x.size());
  // Loads first: fascia-skull connective tissue, an isotropic (zero-length, linear) anchor spring so
  // sliding along the skull is resisted as well as lifting off it, plus the muscles' forces.
  std::fill(out.begin(), out.begin() + f, Eigen::Vector3f::Zero());
  for (int i = 0; i < f; ++i) out[f + i] = skull_springs_[i].k * (skull_[i] - x[f + i]) + muscle_force_[i];
  // Dermis shear: the epidermis keeps its offset from its fascia node (the rest offset, turned with
  // the jaw: skin reference - skull anchor), an isotropic zero-length spring on the relative position.
  const float k_offset = static_cast<float>(options_.k_dermis_offset);
  if (k_offset > 0)
    for (int i = 0; i < f; ++i) {
      const Eigen::Vector3f pull = k_offset * ((skin_reference_[i] - skull_[i]) - (x[i] - x[f + i]));
      out[i] = pull;
      out[f + i] -= pull;
    }
  const float eps = static_cast<float>(options_.biphasic_strain), stiff = static_cast<float>(options_.biphasic_factor);
  // Springs in batches of kBatch: gathered into packets so the square roots and divisions (the
  // pass's critical path) run 4 wide (SpringMagnitudePerLength, one lane per spring).
  constexpr int kBatch = 8;
  using Packet = Eigen::Array<float, kBatch, 1>;
  const size_t count = springs_.size();
  for (size_t base = 0; base < count; base += kBatch) {
    const int m = static_cast<int>(std::min<size_t>(kBatch, count - base));
    Packet dx, dy, dz, rest, k, inv_yield;
    for (int j = 0; j < kBatch; ++j) {
      if (j < m) {
        const Spring& sp = springs_[base + j];
        const Eigen::Vector3f d = x[sp.b] - x[sp.a];
        dx[j] = d.x(), dy[j] = d.y(), dz[j] = d.z();
        rest[j] = sp.rest_length, k[j] = sp.k, inv_yield[j] = sp.inv_yield;
      } else {  // padding lanes: a spring at rest
        dx[j] = 1, dy[j] = 0, dz[j] = 0, rest[j] = 1, k[j] = 0, inv_yield[j] = 0;
      }
    }
    const Packet len = ExactSqrt<kBatch>(dx * dx + dy * dy + dz * dz);
    const Packet s = len - rest;
    const Packet compression = s.min(0.0f);
    const Packet yield = 1.0f - compression * inv_yield;
    const Packet per_length =
        k * ((s.max(0.0f) + (stiff - 1.0f) * (s - eps * rest).max(0.0f)) * yield + compression) / (len * yield);
    const Packet coefficient = (len > 1e-9f).select(per_length, Packet::Zero());
    for (int j = 0; j < m; ++j) {
      const Spring& sp = springs_[base + j];
      const Eigen::Vector3f fa(coefficient[j] * dx[j], coefficient[j] * dy[j], coefficient[j] * dz[j]);
      out[sp.a] += fa;
      out[sp.b] -= fa;
    }
  }
  // Volume preservation: F = -kappa (V - V0) dV/dx per prism, the three tetrahedra's gradients
  // (the volume is e1 . (e2 x e3) per tetrahedron, from the same cross products).
  for (const Prism& p : prisms_) {
    const int node[6] = {p.top[0], p.top[1], p.top[2], f + p.top[0], f + p.top[1], f + p.top[2]};
    static const int tets[3][4] = {{3, 4, 5, 0}, {4, 5, 0, 1}, {5, 0, 1, 2}};
    Eigen::Vector3f g[6];
    for (auto& v : g) v.setZero();
    float volume6 = 0;
    for (const auto& t : tets) {
      const Eigen::Vector3f& p0 = x[node[t[0]]];
      const Eigen::Vector3f e1 = x[node[t[1]]] - p0, e2 = x[node[t[2]]] - p0, e3 = x[node[t[3]]] - p0;
      const Eigen::Vector3f d1 = e2.cross(e3), d2 = e3.cross(e1), d3 = e1.cross(e2);
      volume6 += e1.dot(d1);
      g[t[1]] += d1;
      g[t[2]] += d2;
      g[t[3]] += d3;
      g[t[0]] -= d1 + d2 + d3;
    }
    // (V - V0 in double, as PrismVolume divides: zero at rest exactly)
    const float scale = -p.k * static_cast<float>(static_cast<double>(volume6) / 6.0 - p.rest_volume) / 6.0f;
    for (int j = 0; j < 6; ++j) out[node[j]] += scale * g[j];
  }
  // In-plane area: F = -k psi'(s) ds/dx, ds/da = w x (c - b) (cyclic), below the floor only.
  const float floor = static_cast<float>(options_.area_floor);
  for (const SkinTriangle& t : triangles_) {
    const Eigen::Vector3f &a = x[t.node[0]], &b = x[t.node[1]], &c = x[t.node[2]];
    const float ratio = (b - a).cross(c - a).dot(t.w);
    if (ratio >= floor) continue;
    const float scale = -t.k * internal::AreaLaw(ratio, floor).slope;
    out[t.node[0]] += scale * t.w.cross(c - b);
    out[t.node[1]] += scale * t.w.cross(a - c);
    out[t.node[2]] += scale * t.w.cross(b - a);
  }
  if (options_.k_smooth > 0) {
    smooth_u_.resize(f);
    for (int i = 0; i < f; ++i) smooth_u_[i] = x[i] - skin_reference_[i];
    AddSmoothness(smooth_u_, -static_cast<float>(options_.k_smooth), force);
  }
}

void TissueModel::AddSmoothness(const std::vector<Eigen::Vector3f>& u, float scale,
                                std::vector<Eigen::Vector3f>* out) const {
  const int f = static_cast<int>(free_vertices_.size());
  smooth_r_.resize(f);
  for (int i = 0; i < f; ++i) {  // r = L u
    Eigen::Vector3f sum = Eigen::Vector3f::Zero();
    for (int e = smooth_offset_[i]; e < smooth_offset_[i + 1]; ++e) sum += u[smooth_neighbour_[e]];
    smooth_r_[i] = u[i] - smooth_weight_[i] * sum;
  }
  for (int i = 0; i < f; ++i) {  // out += scale L^T r
    const Eigen::Vector3f r = scale * smooth_r_[i];
    (*out)[i] += r;
    const Eigen::Vector3f rw = smooth_weight_[i] * r;
    for (int e = smooth_offset_[i]; e < smooth_offset_[i + 1]; ++e) (*out)[smooth_neighbour_[e]] -= rw;
  }
}

TissueFrameSummary TissueModel::StepFrame() {
  TissueFrameSummary summary;
  if (options_.settle_after_frames > 0 && held_frames_ >= options_.settle_after_frames) {
    SettleWork(options_.settle_work_per_frame, options_.settle_tolerance);
    force_valid_ = true;  // the settle leaves force_ at pos_
    summary.settling = true;
  } else {
    DynamicSubsteps(&summary);
  }
  held_frames_ = std::min(held_frames_ + 1, 1 << 30);
  summary.residual_force = ResidualForce();
  double ke = 0;
  for (const auto& v : vel_) ke += 0.5 * options_.node_mass * v.squaredNorm();
  summary.kinetic_energy = ke;
  return summary;
}

void TissueModel::DynamicSubsteps(TissueFrameSummary* summary) {
  const std::vector<Eigen::Vector3f> saved_pos = pos_;
  const float dt = static_cast<float>(dt_), inv_m = static_cast<float>(1.0 / options_.node_mass);
  const float drag = static_cast<float>(1.0 / (1.0 + options_.damping_per_s * dt_));  // implicit drag
  for (int s = 0; s < substeps_; ++s) {
    if (!force_valid_) ComputeForces(pos_, &force_);
    force_valid_ = false;
    for (size_t i = 0; i < pos_.size(); ++i) {
      vel_[i] = (vel_[i] + dt * inv_m * force_[i]) * drag;
      pos_[i] += dt * vel_[i];
    }
  }
  summary->substeps = substeps_;
  bool finite = true;
  for (size_t i = 0; i < pos_.size() && finite; ++i) finite = pos_[i].allFinite() && vel_[i].allFinite();
  if (!finite) {  // never expected within the stability bound; keep the last good state
    pos_ = saved_pos;
    std::fill(vel_.begin(), vel_.end(), Eigen::Vector3f::Zero());
    summary->finite = false;
  }
  for (size_t i = 0; i < free_vertices_.size(); ++i) epidermis_[free_vertices_[i]] = pos_[i];
}

double TissueModel::ResidualForce() const {
  if (!force_valid_) ComputeForces(pos_, &force_);
  force_valid_ = true;
  double worst = 0;
  for (const auto& f : force_) worst = std::max(worst, static_cast<double>(f.norm()));
  return worst;
}

double TissueModel::RecomputedResidualForce() const {
  std::vector<Eigen::Vector3f> fresh;
  ComputeForces(pos_, &fresh);
  double worst = 0;
  for (const auto& f : fresh) worst = std::max(worst, static_cast<double>(f.norm()));
  return worst;
}

double TissueModel::HeldForceDrift() const {
  if (!force_valid_) return 0.0;
  std::vector<Eigen::Vector3f> fresh;
  ComputeForces(pos_, &fresh);
  double worst = 0;
  for (size_t i = 0; i < fresh.size(); ++i) worst = std::max(worst, static_cast<double>((fresh[i] - force_[i]).norm()));
  return worst;
}

double TissueModel::PotentialEnergy(const std::vector<Eigen::Vector3f>& x) const {
  const int f = static_cast<int>(free_vertices_.size());
  const double eps = options_.biphasic_strain, stiff = options_.biphasic_factor;
  // Lengths and volumes in double (the line search of the static settle compares nearby values).
  auto at = [&](int n) -> Eigen::Vector3d { return x[n].cast<double>(); };
  double e = 0;
  for (const Spring& s : springs_)
    e += internal::SpringPotential((at(s.a) - at(s.b)).norm() - s.rest_length, s.rest_length, s.k, eps, stiff,
                                   s.inv_yield);
  for (const Spring& s : skull_springs_) e += 0.5 * s.k * (at(s.a) - skull_[s.b].cast<double>()).squaredNorm();
  if (options_.k_dermis_offset > 0)
    for (int i = 0; i < f; ++i)
      e += 0.5 * options_.k_dermis_offset *
           ((at(i) - at(f + i)) - (skin_reference_[i] - skull_[i]).cast<double>()).squaredNorm();
  auto tet6 = [](const Eigen::Vector3d& p0, const Eigen::Vector3d& p1, const Eigen::Vector3d& p2,
                 const Eigen::Vector3d& p3) { return (p1 - p0).dot((p2 - p0).cross(p3 - p0)); };
  for (const Prism& p : prisms_) {
    const Eigen::Vector3d a = at(p.top[0]), b = at(p.top[1]), c = at(p.top[2]);
    const Eigen::Vector3d A = at(f + p.top[0]), B = at(f + p.top[1]), C = at(f + p.top[2]);
    const double v = (tet6(A, B, C, a) + tet6(B, C, a, b) + tet6(C, a, b, c)) / 6.0;
    e += 0.5 * p.k * (v - p.rest_volume) * (v - p.rest_volume);
  }
  for (const SkinTriangle& t : triangles_) {
    const Eigen::Vector3d a = at(t.node[0]);
    const double ratio = (at(t.node[1]) - a).cross(at(t.node[2]) - a).dot(t.w.cast<double>());
    e += t.k * internal::AreaPotential(ratio, options_.area_floor);
  }
  if (options_.k_smooth > 0)
    for (int i = 0; i < f; ++i) {
      Eigen::Vector3d sum = Eigen::Vector3d::Zero();
      for (int k = smooth_offset_[i]; k < smooth_offset_[i + 1]; ++k) {
        const int j = smooth_neighbour_[k];
        sum += at(j) - skin_reference_[j].cast<double>();
      }
      e +=
          0.5 * options_.k_smooth * (at(i) - skin_reference_[i].cast<double>() - smooth_weight_[i] * sum).squaredNorm();
    }
  for (int i = 0; i < f; ++i) e -= muscle_force_[i].cast<double>().dot(at(f + i));
  return e;
}

double TissueModel::Energy() const {
  double e = PotentialEnergy(pos_);
  for (const auto& v : vel_) e += 0.5 * options_.node_mass * v.squaredNorm();
  return e;
}

TissueSettleSummary TissueModel::Settle(int max_frames, double residual_tolerance) {
  TissueSettleSummary summary;
  for (int frame = 0; frame < max_frames; ++frame) {
    const TissueFrameSummary s = StepFrame();
    summary.iterations = frame + 1;
    summary.final_cost = s.residual_force;
    if (s.residual_force < residual_tolerance) {
      summary.converged = true;
      summary.message = "settled after " + std::to_string(frame + 1) + " frames";
      return summary;
    }
  }
  summary.message = "residual force " + std::to_string(summary.final_cost) + " after " + std::to_string(max_frames) +
                    " frames (tolerance " + std::to_string(residual_tolerance) + ")";
  return summary;
}

}  // namespace facecap::face
