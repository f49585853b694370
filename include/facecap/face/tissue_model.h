// Physically based mode: a layered mass-spring tissue under the skin (paper sec. 5; Lee,
// Terzopoulos & Waters 1995). Three layers per skin vertex: the epidermis node (the mesh vertex),
// a fascia node beneath it (fascia_depth_mm along the inward normal, less where the skin curves
// more tightly: tissue_model.cc) and its skull anchor (fixed; in the jaw's region moved by
// FaceModel::JawMove at the vertex's jaw weight). Springs: epidermis edges, fascia edges,
// epidermis-fascia (vertical + cross/shear per edge), biphasic (stiffer beyond biphasic_strain, in
// tension); fascia-skull: an isotropic linear anchor (resists sliding and lifting). Energies: a
// volume-preservation term per epidermis-fascia prism (Lee et al. 1995, sec. 3.3); an in-plane
// area/orientation term per epidermis triangle (tissue_area_law.h); a linearised thin-plate bending
// term on the epidermis' displacement from its jaw-carried rest; a dermis offset term (the
// epidermis keeps its jaw-turned rest offset from its fascia node). Together they keep the settled
// skin fold-free (docs/face.md). Muscles apply forces to fascia nodes:
// muscle_gain * k_fascia_skull * sum_k c_k D_k, with D_k the geometric unit displacement, so the
// equilibrium roughly matches the geometric mode.
// Integrator: semi-implicit (symplectic) Euler with implicit linear drag, substeps chosen from a
// Gershgorin bound on the stiffest node so dt * omega_max <= safety * 2 (docs/face.md). Once the
// DOFs have been held for settle_after_frames frames, a static settle takes over: Newton-CG on
// the potential energy (tissue_settle.cc), a bounded amount of work per frame, until the residual
// force is below settle_tolerance; any change of the DOFs returns to the dynamic integrator.
#pragma once

#include <Eigen/Core>
#include <array>
#include <string>
#include <vector>

#include "facecap/face/face_model.h"

namespace facecap::face {

struct TissueOptions {
  double fascia_depth_mm = 3.0;
  double skull_depth_mm = 8.0;    // (kept for the file format; the anchor sits at the fascia)
  double node_mass = 1.0;         // per node (arbitrary units; only ratios matter)
  double k_epidermis = 40.0;      // per epidermis edge
  double k_fascia = 20.0;         // per fascia edge
  double k_dermis = 30.0;         // epidermis-fascia vertical
  double k_dermis_shear = 10.0;   // epidermis-fascia cross springs
  double k_dermis_offset = 30.0;  // epidermis-fascia offset: E = k/2 |(e - f) - (its rest, carried by the jaw)|^2
  double k_fascia_skull = 20.0;   // fascia-skull anchor
  double k_bend =
      0.0;  // springs across each epidermis edge (its two opposite vertices; was 10, k_smooth replaces them)
  double k_volume = 100.0;  // per epidermis-fascia prism: E = k/2 (V - V0)^2 / |dV0/dx|^2 (0 = off)
  double k_area = 70.0;     // per epidermis triangle: E = k/2 (s0 - s)^2 / |ds/dx|^2 at rest, below s0 (0 = off)
  double k_smooth =
      100.0;  // linearised bending: E = k/2 sum_v |(L u)_v|^2, u = skin - its skull-carried rest (0 = off)
  double area_floor = 0.6;         // s0: the signed area ratio (along the rest normal) below which it acts
  double biphasic_strain = 0.15;   // beyond this stretch a spring is ...
  double biphasic_factor = 3.0;    // ... this many times stiffer (tension only: collagen)
  double compression_yield = 0.1;  // sheet springs saturate in compression at k * this * rest (0 = linear)
  double muscle_gain = 2.0;
  double damping_per_s = 4.0;  // linear drag on every node's velocity (about 2 sqrt(lambda_min): docs/face.md)
  double frame_dt_s = 1.0 / 60.0;
  double safety = 0.45;  // fraction of the stability limit dt*omega < 2
  // Static settle (tissue_settle.cc), once the DOFs are held:
  int settle_after_frames = 45;       // frames of unchanged DOFs before it starts (0 = never: dynamics only)
  int settle_work_per_frame = 2;      // passes (Hessian products, force/energy evaluations) per frame, about 6 ms
  double settle_tolerance = 0.01;     // residual force (max-norm) at which it stops
  int settle_cg_iterations = 300;     // conjugate-gradient iterations per Newton step, at most
  double settle_cg_tolerance = 0.01;  // relative (L2) residual that ends a Newton step's CG solve
  double settle_max_step_mm = 1.0;    // initial trust radius: largest node move of a Newton step (adapts 1/64..16x)
  void Check() const;                 // throws facecap::Error naming a field out of range
};

// What a frame did.
struct TissueFrameSummary {
  int substeps = 0;
  double residual_force = 0.0;  // max |net force| over free nodes at the end of the frame
  double kinetic_energy = 0.0;
  bool finite = true;     // false: a non-finite state was rolled back (never expected)
  bool settling = false;  // the static settle ran this frame (held DOFs; velocities zero)
};

// Settling to equilibrium (an iterative solve).
struct TissueSettleSummary {
  bool converged = false;
  int iterations = 0;       // frames
  double final_cost = 0.0;  // residual force
  std::string message;
};

class TissueModel {
 public:
  // Builds the layers for `model`'s rest mesh. Throws facecap::Error for bad options.
  TissueModel(const FaceModel& model, const TissueOptions& options = {});

  // Sets the muscle contractions and jaw angle held from now on (clamped to their ranges).
  void SetDofs(const std::vector<double>& dofs);
  // Advances one frame (frame_dt_s).
  TissueFrameSummary StepFrame();
  // Steps frames until the residual force is below tolerance (or max_frames).
  TissueSettleSummary Settle(int max_frames, double residual_tolerance);
  // Back to rest, at rest.
  void Reset();
  // The static equilibrium for the held DOFs at once (Newton-CG without a per-frame budget, at most
  // max_newton_steps steps), from the current state; velocities are zeroed. iterations = Newton steps.
  TissueSettleSummary SolveStatic(int max_newton_steps, double residual_tolerance);

  // Epidermis positions = the mesh's vertex positions (static vertices stay at rest).
  const std::vector<Eigen::Vector3f>& positions_mm() const { return epidermis_; }
  // Total mechanical energy: kinetic + spring potential - work potential of the muscle forces.
  double Energy() const;
  double ResidualForce() const;
  // The same from a fresh force pass.
  double RecomputedResidualForce() const;
  // Largest difference, over the nodes, between the held forces (which SetDofs updates by the change
  // of the loads instead of recomputing them) and a fresh force pass: 0 up to rounding (a check of
  // that shortcut); 0 when no forces are held.
  double HeldForceDrift() const;
  int SubstepsPerFrame() const { return substeps_; }
  int NodeCount() const { return static_cast<int>(pos_.size()); }
  int SpringCount() const { return static_cast<int>(springs_.size()); }

 private:
  struct Spring {
    int a, b;
    float rest_length, k;
    float inv_yield;  // 1 / compression yield length (1/mm; 0 = linear in compression): tissue_spring_law.h
  };
  // One epidermis-fascia prism (top a b c, bottom a' b' c' = f + a ...), split into three tetrahedra.
  struct Prism {
    int top[3];
    double rest_volume;  // exactly PrismVolume at rest (so rest is an exact equilibrium)
    float k;             // k_volume / |dV/dx|^2 at rest
  };
  // One epidermis triangle's area term (tissue_area_law.h): s = ((b - a) x (c - a)) . w.
  struct SkinTriangle {
    int node[3];
    Eigen::Vector3f w;  // unit rest normal / (2 rest area), 1/mm^2
    float k;            // k_area / |ds/dx|^2 at rest (mm^2)
  };
  // out[i] += scale * (L^T L u)_i over the epidermis nodes, u given per node (the smoothness term's
  // gradient / Hessian; L = the umbrella Laplacian, static neighbours counted with u = 0).
  void AddSmoothness(const std::vector<Eigen::Vector3f>& u, float scale, std::vector<Eigen::Vector3f>* out) const;
  double PrismVolume(const std::vector<Eigen::Vector3f>& x, const Prism& p) const;
  // dV/dx at node positions x (g[0..2] top, g[3..5] bottom); returns the volume too.
  double PrismGradient(const std::vector<Eigen::Vector3f>& x, const Prism& p, std::array<Eigen::Vector3f, 6>* g) const;
  // Net force on every free node at node positions x (= -dU/dx).
  void ComputeForces(const std::vector<Eigen::Vector3f>& x, std::vector<Eigen::Vector3f>* force) const;
  void UpdateSkull();
  // Potential energy U at node positions x (double): springs + anchors + prisms - muscle work.
  double PotentialEnergy(const std::vector<Eigen::Vector3f>& x) const;
  // Static settle (tissue_settle.cc): the projected Hessian of U at pos_ and its block-Jacobi inverse.
  struct SpringCurvature {
    Eigen::Vector3f dir;  // unit, a -> b
    float along, across;  // H = across I + (along - across) dir dir^T
  };
  void Linearize();
  void ApplyHessian(const std::vector<Eigen::Vector3f>& v, std::vector<Eigen::Vector3f>* out) const;
  // One budgeted slice of the settle: spends up to `work` passes; returns the passes spent.
  int SettleWork(int work, double tolerance);
  void DynamicSubsteps(TissueFrameSummary* summary);
  // The settle's Newton-CG state, carried across frames.
  enum class SettlePhase { kOff, kNewtonStep, kConjugateGradient, kLineSearch, kDone };
  struct SettleState {
    SettlePhase phase = SettlePhase::kOff;
    std::vector<Eigen::Vector3f> step, r, z, p, q, trial, trial_force;
    double energy = 0;                                       // U at pos_
    double rz = 0, r0 = 0, previous_r0 = 0, eta = 0.5;       // CG
    double radius = 1, slope = 0, curvature = 0, alpha = 1;  // trust region (mm) and line search
    int cg = 0, halvings = 0, newton_steps = 0;
  };

  const FaceModel& model_;
  TissueOptions options_;
  int vertex_count_ = 0;
  std::vector<int> free_vertices_;                     // simulated skin vertices
  std::vector<int> node_of_vertex_;                    // mesh vertex -> free index (-1: static)
  std::vector<int> jaw_skull_;                         // free indices whose skull anchor the jaw moves
  std::vector<Eigen::Vector3f> pos_, vel_;             // free nodes (epidermis then fascia)
  std::vector<Eigen::Vector3f> skull_rest_, skull_;    // one per free vertex
  std::vector<Spring> springs_;                        // between free nodes
  std::vector<Spring> skull_springs_;                  // a = fascia node, b = skull index
  std::vector<Prism> prisms_;                          // volume (layer thickness) preservation
  std::vector<SkinTriangle> triangles_;                // in-plane area/orientation of the epidermis
  std::vector<int> smooth_offset_, smooth_neighbour_;  // per epidermis node: its free mesh neighbours (CSR)
  std::vector<float> smooth_weight_;                   // per epidermis node: 1 / its mesh degree
  std::vector<float> smooth_diagonal_;                 // per epidermis node: (L^T L)_ii
  std::vector<Eigen::Vector3f> skin_reference_;        // per epidermis node: its rest position carried by the jaw
  mutable std::vector<Eigen::Vector3f> smooth_u_, smooth_r_;  // scratch
  std::vector<Eigen::Vector3f> muscle_force_;                 // per fascia node (index f)
  std::vector<Eigen::Vector3f> previous_load_;                // SetDofs' scratch: the muscle forces before
  std::vector<Eigen::Vector3f> epidermis_;                    // output, per mesh vertex
  std::vector<double> dofs_;
  int substeps_ = 1;
  double dt_ = 0.0;
  mutable std::vector<Eigen::Vector3f> force_;
  mutable bool force_valid_ = false;        // force_ holds the forces at pos_ (reused by the next substep)
  std::vector<SpringCurvature> curvature_;  // per spring, at the linearisation point
  std::vector<std::array<Eigen::Vector3f, 6>> prism_gradient_;  // per prism, dV/dx there
  std::vector<float> prism_excess_;                             // per prism, V - V0 there
  std::vector<float> triangle_ratio_;                           // per skin triangle, s there
  SettleState settle_;
  int held_frames_ = 0;                         // frames stepped since the DOFs last changed
  std::vector<Eigen::Matrix3f> block_inverse_;  // per node, inverse 3x3 diagonal block
};

}  // namespace facecap::face
