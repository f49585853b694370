// The tissue's static settle: Newton's method on the potential energy U(x) (springs, anchors,
// prisms, minus the muscles' work) with a matrix-free, block-Jacobi preconditioned conjugate
// gradient solve per step (Nocedal & Wright 2006, alg. 7.1 "line search Newton-CG") and a
// backtracking (Armijo) line search on U, so U never grows. The Hessian is exact (springs: axial
// slope and transverse m / l, negative in compression; prisms: kappa (g g^T + (V - V0) d2V/dx2)),
// since a Gauss-Newton or PSD-projected one converged only linearly where the smile compresses
// the cheek (docs/face.md); where CG meets negative curvature it stops with the step so far (or
// the preconditioned steepest descent), which is still a descent direction.
#include <Eigen/Dense>
#include <algorithm>
#include <cmath>

#include "facecap/face/tissue_model.h"
#include "tissue_area_law.h"
#include "tissue_spring_law.h"

namespace facecap::face {
namespace {

double Dot(const std::vector<Eigen::Vector3f>& a, const std::vector<Eigen::Vector3f>& b) {
  double s = 0;
  for (size_t i = 0; i < a.size(); ++i) s += static_cast<double>(a[i].dot(b[i]));
  return s;
}

double MaxNorm(const std::vector<Eigen::Vector3f>& a) {
  float worst = 0;
  for (const auto& v : a) worst = std::max(worst, v.squaredNorm());
  return std::sqrt(static_cast<double>(worst));
}

}  // namespace

void TissueModel::Linearize() {
  const float eps = static_cast<float>(options_.biphasic_strain), stiff = static_cast<float>(options_.biphasic_factor);
  curvature_.resize(springs_.size());
  std::vector<Eigen::Matrix3f> block(pos_.size(), Eigen::Matrix3f::Zero());
  for (size_t i = 0; i < springs_.size(); ++i) {
    const Spring& s = springs_[i];
    const Eigen::Vector3f d = pos_[s.b] - pos_[s.a];
    const float len = d.norm();
    SpringCurvature& c = curvature_[i];
    if (len <= 1e-9f) {
      c = {Eigen::Vector3f::Zero(), 0.0f, 0.0f};
      continue;
    }
    const auto law = internal::SpringLaw(len - s.rest_length, s.rest_length, s.k, eps, stiff, s.inv_yield);
    const float magnitude = law.magnitude;
    c.dir = d / len;
    c.along = law.slope;
    c.across = magnitude / len;
    const float across_block = std::max(c.across, 0.0f);  // the preconditioner stays definite
    const Eigen::Matrix3f h =
        across_block * Eigen::Matrix3f::Identity() + (c.along - across_block) * c.dir * c.dir.transpose();
    block[s.a] += h;
    block[s.b] += h;
  }
  for (const Spring& s : skull_springs_) block[s.a] += s.k * Eigen::Matrix3f::Identity();
  const float k_offset = static_cast<float>(options_.k_dermis_offset);
  for (int i = 0; i < static_cast<int>(free_vertices_.size()); ++i) {
    block[i] += k_offset * Eigen::Matrix3f::Identity();
    block[free_vertices_.size() + i] += k_offset * Eigen::Matrix3f::Identity();
  }
  const int f = static_cast<int>(free_vertices_.size());
  prism_gradient_.resize(prisms_.size());
  prism_excess_.resize(prisms_.size());
  for (size_t i = 0; i < prisms_.size(); ++i) {
    const Prism& p = prisms_[i];
    prism_excess_[i] = static_cast<float>(PrismGradient(pos_, p, &prism_gradient_[i]) - p.rest_volume);
    for (int j = 0; j < 6; ++j) {
      const Eigen::Vector3f& g = prism_gradient_[i][j];
      block[j < 3 ? p.top[j] : f + p.top[j - 3]] += p.k * g * g.transpose();
    }
  }
  const float floor = static_cast<float>(options_.area_floor);
  triangle_ratio_.resize(triangles_.size());
  for (size_t i = 0; i < triangles_.size(); ++i) {
    const SkinTriangle& t = triangles_[i];
    const Eigen::Vector3f &a = pos_[t.node[0]], &b = pos_[t.node[1]], &c = pos_[t.node[2]];
    triangle_ratio_[i] = (b - a).cross(c - a).dot(t.w);
    if (triangle_ratio_[i] >= floor) continue;
    const Eigen::Vector3f g[3] = {t.w.cross(c - b), t.w.cross(a - c), t.w.cross(b - a)};
    for (int j = 0; j < 3; ++j) block[t.node[j]] += t.k * g[j] * g[j].transpose();
  }
  if (options_.k_smooth > 0)
    for (int i = 0; i < f; ++i)
      block[i] += static_cast<float>(options_.k_smooth) * smooth_diagonal_[i] * Eigen::Matrix3f::Identity();
  block_inverse_.resize(pos_.size());
  for (size_t n = 0; n < pos_.size(); ++n) {
    bool invertible = false;
    block[n].computeInverseWithCheck(block_inverse_[n], invertible, 1e-12f);
    if (!invertible) block_inverse_[n] = Eigen::Matrix3f::Identity() / std::max(block[n].trace(), 1e-6f);
  }
}

void TissueModel::ApplyHessian(const std::vector<Eigen::Vector3f>& v, std::vector<Eigen::Vector3f>* out) const {
  const int f = static_cast<int>(free_vertices_.size());
  out->assign(v.size(), Eigen::Vector3f::Zero());
  for (size_t i = 0; i < springs_.size(); ++i) {
    const Spring& s = springs_[i];
    const SpringCurvature& c = curvature_[i];
    const Eigen::Vector3f dv = v[s.a] - v[s.b];
    const Eigen::Vector3f h = c.across * dv + ((c.along - c.across) * c.dir.dot(dv)) * c.dir;
    (*out)[s.a] += h;
    (*out)[s.b] -= h;
  }
  for (const Spring& s : skull_springs_) (*out)[s.a] += s.k * v[s.a];
  if (options_.k_dermis_offset > 0) {
    const float k_offset = static_cast<float>(options_.k_dermis_offset);
    for (int i = 0; i < f; ++i) {
      const Eigen::Vector3f h = k_offset * (v[i] - v[f + i]);
      (*out)[i] += h;
      (*out)[f + i] -= h;
    }
  }
  for (size_t i = 0; i < prisms_.size(); ++i) {
    const Prism& p = prisms_[i];
    const auto& g = prism_gradient_[i];
    const int node[6] = {p.top[0], p.top[1], p.top[2], f + p.top[0], f + p.top[1], f + p.top[2]};
    float gv = 0;
    for (int j = 0; j < 6; ++j) gv += g[j].dot(v[node[j]]);
    gv *= p.k;
    for (int j = 0; j < 6; ++j) (*out)[node[j]] += gv * g[j];
    // Second-order part kappa (V - V0) d(grad V)/dx . v, tetrahedron by tetrahedron (PrismVolume's
    // split: (A B C a), (B C a b), (C a b c), i.e. local nodes (3 4 5 0), (4 5 0 1), (5 0 1 2)).
    const float excess = p.k * prism_excess_[i];
    if (excess == 0.0f) continue;
    static const int tets[3][4] = {{3, 4, 5, 0}, {4, 5, 0, 1}, {5, 0, 1, 2}};
    const float scale = excess / 6.0f;
    for (const auto& t : tets) {
      const Eigen::Vector3f& p0 = pos_[node[t[0]]];
      const Eigen::Vector3f e1 = pos_[node[t[1]]] - p0, e2 = pos_[node[t[2]]] - p0, e3 = pos_[node[t[3]]] - p0;
      const Eigen::Vector3f& v0 = v[node[t[0]]];
      const Eigen::Vector3f d1 = v[node[t[1]]] - v0, d2 = v[node[t[2]]] - v0, d3 = v[node[t[3]]] - v0;
      const Eigen::Vector3f h1 = d2.cross(e3) + e2.cross(d3), h2 = d3.cross(e1) + e3.cross(d1),
                            h3 = d1.cross(e2) + e1.cross(d2);
      (*out)[node[t[1]]] += scale * h1;
      (*out)[node[t[2]]] += scale * h2;
      (*out)[node[t[3]]] += scale * h3;
      (*out)[node[t[0]]] -= scale * (h1 + h2 + h3);
    }
  }
  if (options_.k_smooth > 0) AddSmoothness(v, static_cast<float>(options_.k_smooth), out);
  // Area terms below the floor: k (psi'' (g . v) g + psi' dg), dg_a = w x (v_c - v_b) (cyclic).
  const float floor = static_cast<float>(options_.area_floor);
  for (size_t i = 0; i < triangles_.size(); ++i) {
    if (triangle_ratio_[i] >= floor) continue;
    const SkinTriangle& t = triangles_[i];
    const auto law = internal::AreaLaw(triangle_ratio_[i], floor);
    const Eigen::Vector3f &a = pos_[t.node[0]], &b = pos_[t.node[1]], &c = pos_[t.node[2]];
    const Eigen::Vector3f &va = v[t.node[0]], &vb = v[t.node[1]], &vc = v[t.node[2]];
    const Eigen::Vector3f ga = t.w.cross(c - b), gb = t.w.cross(a - c), gc = t.w.cross(b - a);
    const float gv = t.k * law.curvature * (ga.dot(va) + gb.dot(vb) + gc.dot(vc));
    const float bend = t.k * law.slope;
    (*out)[t.node[0]] += gv * ga + bend * t.w.cross(vc - vb);
    (*out)[t.node[1]] += gv * gb + bend * t.w.cross(va - vc);
    (*out)[t.node[2]] += gv * gc + bend * t.w.cross(vb - va);
  }
}

int TissueModel::SettleWork(int work, double tolerance) {
  SettleState& st = settle_;
  const size_t n = pos_.size();
  int spent = 0;
  auto precondition = [&] {
    for (size_t i = 0; i < n; ++i) st.z[i] = block_inverse_[i] * st.r[i];
  };
  while (spent < work && st.phase != SettlePhase::kDone) {
    if (st.phase == SettlePhase::kOff) {  // entering: the motion stops here, kinetic energy is dropped
      std::fill(vel_.begin(), vel_.end(), Eigen::Vector3f::Zero());
      for (auto* v : {&st.step, &st.r, &st.z, &st.p, &st.q, &st.trial, &st.trial_force}) v->resize(n);
      if (!force_valid_) {
        ComputeForces(pos_, &force_);
        ++spent;
      }
      force_valid_ = true;
      st.energy = PotentialEnergy(pos_);
      st.newton_steps = 0;
      st.previous_r0 = 0;
      st.radius = options_.settle_max_step_mm;
      st.phase = SettlePhase::kNewtonStep;
    } else if (st.phase == SettlePhase::kNewtonStep) {  // linearise; PCG on H step = force from 0
      if (MaxNorm(force_) < tolerance) {
        st.phase = SettlePhase::kDone;
        break;
      }
      Linearize();
      ++spent;
      std::fill(st.step.begin(), st.step.end(), Eigen::Vector3f::Zero());
      st.r = force_;
      precondition();
      st.p = st.z;
      st.rz = Dot(st.r, st.z);
      st.r0 = std::sqrt(Dot(st.r, st.r));
      // Forcing term (Eisenstat & Walker 1996, choice 2): loose solves far from the solution,
      // settle_cg_tolerance near it.
      st.eta = st.newton_steps == 0 || st.previous_r0 <= 0
                   ? 0.5
                   : std::clamp(0.9 * std::pow(st.r0 / st.previous_r0, 2.0), options_.settle_cg_tolerance, 0.5);
      st.previous_r0 = st.r0;
      st.cg = 0;
      st.phase = SettlePhase::kConjugateGradient;
    } else if (st.phase == SettlePhase::kConjugateGradient) {  // one iteration
      bool finished = st.cg >= options_.settle_cg_iterations;
      if (!finished) {
        ApplyHessian(st.p, &st.q);
        ++spent;
        const double pq = Dot(st.p, st.q);
        if (!(pq > 0)) {  // negative curvature: keep the step so far (first iteration: the descent z)
          if (st.cg == 0) st.step = st.z;
          finished = true;
        } else {
          const float alpha = static_cast<float>(st.rz / pq);
          for (size_t i = 0; i < n; ++i) {
            st.step[i] += alpha * st.p[i];
            st.r[i] -= alpha * st.q[i];
          }
          ++st.cg;
          // Stop at the forcing tolerance, or (Steihaug 1983) once the step leaves the trust region.
          if (std::sqrt(Dot(st.r, st.r)) < st.eta * st.r0 || MaxNorm(st.step) > st.radius) {
            finished = true;
          } else {
            precondition();
            const double rz = Dot(st.r, st.z);
            const float beta = static_cast<float>(rz / st.rz);
            st.rz = rz;
            for (size_t i = 0; i < n; ++i) st.p[i] = st.z[i] + beta * st.p[i];
          }
        }
      }
      if (!finished) continue;
      st.slope = Dot(force_, st.step);               // -grad U . step
      st.curvature = st.slope - Dot(st.r, st.step);  // step . H step (H step = force - r)
      st.alpha = std::min(1.0, st.radius / std::max(MaxNorm(st.step), 1e-12));
      st.halvings = 0;
      st.phase = st.slope > 0 ? SettlePhase::kLineSearch : SettlePhase::kDone;
    } else {  // kLineSearch: one trial of the backtracking (Armijo, c = 1e-4) search on U
      for (size_t i = 0; i < n; ++i) st.trial[i] = pos_[i] + static_cast<float>(st.alpha) * st.step[i];
      const double e = PotentialEnergy(st.trial);
      ++spent;
      const double decrease = st.energy - e;
      if (decrease >= 1e-4 * st.alpha * st.slope) {  // (false for a NaN)
        // Trust radius (max-norm, mm): grows when the quadratic model predicted the decrease well.
        const double predicted = st.alpha * st.slope - 0.5 * st.alpha * st.alpha * st.curvature;
        const double moved = st.alpha * MaxNorm(st.step);
        if (predicted > 0 && decrease > 0.75 * predicted && moved > 0.5 * st.radius)
          st.radius = std::min(2.0 * st.radius, 16.0 * options_.settle_max_step_mm);
        else if (!(predicted > 0) || decrease < 0.25 * predicted)
          st.radius = std::max(0.5 * st.radius, options_.settle_max_step_mm / 64.0);
        st.energy = e;
        pos_.swap(st.trial);
        ComputeForces(pos_, &force_);
        ++spent;
        ++st.newton_steps;
        st.phase = SettlePhase::kNewtonStep;
      } else if (++st.halvings < 12) {
        st.alpha *= 0.5;
        st.radius = std::max(0.5 * st.radius, options_.settle_max_step_mm / 64.0);
      } else {  // no decrease left to find: U is flat to double precision (float positions' floor)
        ++st.newton_steps;
        st.phase = SettlePhase::kDone;
      }
    }
  }
  for (size_t i = 0; i < free_vertices_.size(); ++i) epidermis_[free_vertices_[i]] = pos_[i];
  return spent;
}

TissueSettleSummary TissueModel::SolveStatic(int max_newton_steps, double residual_tolerance) {
  TissueSettleSummary summary;
  settle_.phase = SettlePhase::kOff;
  int passes = 0;
  while (settle_.phase != SettlePhase::kDone && settle_.newton_steps < max_newton_steps)
    passes += SettleWork(1, residual_tolerance);
  summary.iterations = settle_.newton_steps;
  summary.final_cost = ResidualForce();
  summary.converged = summary.final_cost < residual_tolerance;
  summary.message = "Newton-CG: " + std::to_string(settle_.newton_steps) + " steps, " + std::to_string(passes) +
                    " passes, residual force " + std::to_string(summary.final_cost);
  settle_.phase = SettlePhase::kDone;  // held DOFs: nothing more to do until they change
  return summary;
}

}  // namespace facecap::face
