#include "facecap/perform/character.h"

#include <algorithm>
#include <cmath>
#include <set>

#include "facecap/core/error.h"

namespace facecap::perform {

void Character::Check(const std::string& where) const {
  if (neutral.positions_mm.empty()) throw Error(where + ": the character's neutral mesh has no vertices");
  if (target_names.empty() || target_offsets_mm.empty())
    throw Error(where + ": the character has no morph targets (blendshapes) to drive");
  if (target_names.size() != target_offsets_mm.size())
    throw Error(where + ": " + std::to_string(target_offsets_mm.size()) + " morph targets but " +
                std::to_string(target_names.size()) + " names");
  std::set<std::string> seen;
  for (size_t k = 0; k < target_names.size(); ++k) {
    if (target_names[k].empty()) throw Error(where + ": morph target " + std::to_string(k) + " has an empty name");
    if (!seen.insert(target_names[k]).second)
      throw Error(where + ": two morph targets are named '" + target_names[k] + "' (names must be unique)");
    if (target_offsets_mm[k].size() != neutral.positions_mm.size())
      throw Error(where + ": morph target '" + target_names[k] + "' has " +
                  std::to_string(target_offsets_mm[k].size()) + " vertices, the neutral mesh has " +
                  std::to_string(neutral.positions_mm.size()));
  }
}

std::vector<Eigen::Vector3f> Character::PositionsFor(const std::vector<double>& weights) const {
  std::vector<Eigen::Vector3f> p = neutral.positions_mm;
  for (size_t k = 0; k < weights.size() && k < target_offsets_mm.size(); ++k) {
    if (weights[k] == 0) continue;
    const float w = static_cast<float>(weights[k]);
    for (size_t i = 0; i < p.size(); ++i) p[i] += w * target_offsets_mm[k][i];
  }
  return p;
}

Character BakeArkitCharacter(const face::FaceModel& face) {
  Character c;
  c.name = "default_face_arkit";
  c.neutral = face.rest();
  auto bake = [&](const std::string& name, const std::vector<double>& dofs) {
    std::vector<Eigen::Vector3f> p;
    face.DeformGeometric(dofs, &p);
    std::vector<Eigen::Vector3f> d(p.size());
    for (size_t i = 0; i < p.size(); ++i) d[i] = p[i] - face.rest().positions_mm[i];
    c.target_names.push_back(name);
    c.target_offsets_mm.push_back(std::move(d));
  };
  for (const auto& [channel, terms] : ArkitMuscleRules()) {
    // The contraction at which the channel reads 1: every muscle of the rule at 1 / sum(weights).
    double sum = 0;
    for (const auto& t : terms) sum += t.weight;
    std::vector<double> dofs = face.RestDofs();
    bool any = false;
    for (const auto& t : terms) {
      const int d = face.FindDof(t.muscle);
      if (d < 0 || d == face.JawDof()) continue;
      dofs[d] = std::min(face.DofMax(d), 1.0 / std::max(sum, 1e-6));
      any = true;
    }
    if (any) bake(ArkitChannelNames()[channel], dofs);
  }
  std::vector<double> jaw = face.RestDofs();
  jaw[face.JawDof()] = face.DofMax(face.JawDof());
  bake("jawOpen", jaw);
  c.Check("baked ARKit character");
  return c;
}

bool BlendshapeSolveOptions::IsValid(std::string* error) const {
  if (!(regularisation_mm2 >= 0) || !(smoothness_mm2 >= 0) || !std::isfinite(regularisation_mm2) ||
      !std::isfinite(smoothness_mm2) || max_sweeps < 1 || !(tolerance > 0)) {
    if (error) *error = "blendshape solve: regularisation and smoothness must be >= 0, max_sweeps >= 1, tolerance > 0";
    return false;
  }
  if (regularisation_mm2 + smoothness_mm2 <= 0) {
    if (error) *error = "blendshape solve: regularisation + smoothness must be > 0 (else unseen shapes are free)";
    return false;
  }
  return true;
}

BlendshapeSolver::BlendshapeSolver(const Character& character, std::vector<int> marker_vertices,
                                   BlendshapeSolveOptions options)
    : character_(character), marker_vertices_(std::move(marker_vertices)), options_(options) {
  character_.Check("blendshape solve");
  std::string why;
  if (!options_.IsValid(&why)) throw Error(why);
  const int nv = static_cast<int>(character_.neutral.positions_mm.size());
  for (size_t m = 0; m < marker_vertices_.size(); ++m)
    if (marker_vertices_[m] >= nv)
      throw Error("blendshape solve: marker " + std::to_string(m) + " is paired with vertex " +
                  std::to_string(marker_vertices_[m]) + ", the character has " + std::to_string(nv));
  for (const auto& name : character_.target_names) {
    const auto i = ArkitChannelIndex(name);
    arkit_index_.push_back(i ? *i : -1);
  }
}

BlendshapeSolveSummary BlendshapeSolver::Solve(const std::vector<Eigen::Vector3d>& targets_mm,
                                               const ArkitValues* arkit) {
  if (targets_mm.size() != marker_vertices_.size())
    throw Error("blendshape solve: " + std::to_string(targets_mm.size()) + " marker targets, the solver has " +
                std::to_string(marker_vertices_.size()) + " markers");
  const int nk = static_cast<int>(character_.target_names.size());
  std::vector<int> used;
  for (size_t m = 0; m < marker_vertices_.size(); ++m)
    if (marker_vertices_[m] >= 0 && targets_mm[m].allFinite()) used.push_back(static_cast<int>(m));
  // A: rows = the used markers' coordinates, columns = the shapes there; b = target - neutral.
  Eigen::MatrixXd a(3 * used.size(), nk);
  Eigen::VectorXd b(3 * used.size());
  for (size_t r = 0; r < used.size(); ++r) {
    const int v = marker_vertices_[used[r]];
    b.segment<3>(3 * r) = targets_mm[used[r]] - character_.neutral.positions_mm[v].cast<double>();
    for (int k = 0; k < nk; ++k) a.block<3, 1>(3 * r, k) = character_.target_offsets_mm[k][v].cast<double>();
  }
  Eigen::VectorXd prior = Eigen::VectorXd::Zero(nk), prev = Eigen::VectorXd::Zero(nk);
  if (arkit)
    for (int k = 0; k < nk; ++k)
      if (arkit_index_[k] >= 0) prior[k] = (*arkit)[arkit_index_[k]];
  const bool have_prev = static_cast<int>(previous_.size()) == nk;
  if (have_prev) prev = Eigen::Map<const Eigen::VectorXd>(previous_.data(), nk);
  const double lambda = options_.regularisation_mm2, mu = have_prev ? options_.smoothness_mm2 : 0.0;
  Eigen::MatrixXd h = a.transpose() * a;
  h.diagonal().array() += lambda + mu;
  const Eigen::VectorXd g = a.transpose() * b + lambda * prior + mu * prev;
  // Start from the previous frame (warm start), projected Gauss-Seidel sweeps.
  Eigen::VectorXd w = have_prev ? prev : prior;
  w = w.cwiseMax(0.0).cwiseMin(1.0);
  BlendshapeSolveSummary s;
  for (s.sweeps = 1; s.sweeps <= options_.max_sweeps; ++s.sweeps) {
    double change = 0;
    for (int k = 0; k < nk; ++k) {
      if (!(h(k, k) > 0)) continue;
      const double r = g[k] - h.row(k).dot(w) + h(k, k) * w[k];
      const double wk = std::clamp(r / h(k, k), 0.0, 1.0);
      change = std::max(change, std::abs(wk - w[k]));
      w[k] = wk;
    }
    if (change < options_.tolerance) {
      s.converged = true;
      break;
    }
  }
  s.sweeps = std::min(s.sweeps, options_.max_sweeps);
  s.weights.assign(w.data(), w.data() + nk);
  s.markers_used = static_cast<int>(used.size());
  if (!used.empty()) s.rms_residual_mm = std::sqrt((a * w - b).squaredNorm() / used.size());
  previous_ = s.weights;
  return s;
}

}  // namespace facecap::perform
