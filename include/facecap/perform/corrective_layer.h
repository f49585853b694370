// The corrective layer after the muscle IK (issue 12): what the muscles cannot reach at the
// markers (target - solved marker vertex) is spread over the surface so the face passes through
// its markers while the muscles carry what lies between them. The spread is a radial basis
// interpolation over *surface* distance (Dijkstra along mesh edges from each marker vertex, so the
// upper lip never follows a lower-lip marker across the mouth slit) with a compactly supported
// Wendland C2 kernel (Wendland 1995): phi(d) = (1 - d/R)^4 (4 d/R + 1) for d < R, 0 beyond, so
// the correction fades to exactly zero at radius R from every marker. Each vertex's correction is
// bounded by the largest marker residual of the frame (no overshoot between markers).
#pragma once

#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include "facecap/core/mesh.h"

namespace facecap::perform {

// Which layer follows the IK: none (pure muscles) or the surface RBF above.
enum class CorrectiveKind { kNone, kSurface };
const char* CorrectiveKindName(CorrectiveKind kind);                         // "none", "surface"
std::optional<CorrectiveKind> ParseCorrectiveKind(const std::string& name);  // nullopt for unknown

struct CorrectiveOptions {
  CorrectiveKind kind = CorrectiveKind::kSurface;
  double radius_mm = 100.0;      // R: support of the kernel, surface mm (docs/perform.md: 35-140 mm measured)
  double regularisation = 1e-3;  // added to the kernel matrix' diagonal (relative; 0 = exact)
  double bound_factor = 1.0;     // a vertex's correction <= this x the frame's largest residual
  // The pipeline: spread the residual to the markers as measured (true), or to the targets the IK
  // fitted after its head-frame refinement (false; the face then follows that rigid correction).
  bool to_measured_targets = true;
  // How much of the muscles' displacement the output keeps (gamma; the rest of the marker motion is
  // then spread like the residual), chosen per frame from how well the muscles explain the markers:
  // q = RMS |target - muscle vertex| / RMS |target - rest vertex| over the markers; gamma = 1 for
  // q <= trust_full_below, min_muscle_weight for q >= trust_none_above, linear between. gamma < 1
  // keeps the face on its markers (the spread interpolates them) and leaves a well explained frame
  // (q small: the synthetic subject, q ~ 0) exactly as the muscles made it. min_muscle_weight = 1:
  // muscles + correction always (session 3/4's layer); 0: the surface RBF alone when q is large.
  // Defaults chosen by leave-one-expression-group-out on ICT-FaceKit (docs/benchmarks.md, issue 12 s5).
  double min_muscle_weight = 0.2;
  double trust_full_below = 0.2;
  double trust_none_above = 0.4;
  // How the motion the muscles are not trusted with, (1 - gamma) x (target - rest) at the markers, is
  // spread (issue 12, session 7): this share by a thin-plate spline (r^2 log r with its affine part,
  // Bookstein 1989: the classic marker-driven deformation, which bends least between the markers),
  // the rest by the surface RBF above. Per vertex the share fades over what the jaw carries
  // (SetPlateMask): the thin plate works in straight-line distance, so it would drag the lips across
  // the mouth's slit and extrapolate its affine part into the chin. 0 = sessions 5-6 (surface only).
  // Chosen by leave one expression group out on ICT-FaceKit (docs/benchmarks.md, issue 12 session 7).
  double plate_share = 0.5;
  // gamma for a frame's q (see above).
  double MuscleWeight(double q) const;
  bool IsValid(std::string* error) const;
};

// Precomputed surface distances from the marker vertices; Apply() runs per frame.
class CorrectiveLayer {
 public:
  // `marker_vertices`: one vertex per marker (-1: the marker has none, never used). `scale` multiplies
  // radius_mm (a bigger face, a bigger support). Throws facecap::Error for invalid options, an empty
  // mesh or a vertex out of range.
  CorrectiveLayer(const Mesh& rest, std::vector<int> marker_vertices, CorrectiveOptions options = {},
                  double scale = 1.0);

  // Adds the correction for per-marker residuals (target - achieved, mesh mm) to `positions_mm`
  // (all vertices). Markers with `used[i]` false or a non-finite residual do not take part. No
  // effect for kind kNone or with no usable marker. Throws facecap::Error for wrong sizes.
  void Apply(const std::vector<Eigen::Vector3d>& residual_mm, const std::vector<bool>& used,
             std::vector<Eigen::Vector3f>* positions_mm) const;

  // The correction at each vertex (mm) for the residuals, without adding it.
  std::vector<Eigen::Vector3f> Field(const std::vector<Eigen::Vector3d>& residual_mm,
                                     const std::vector<bool>& used) const;

  // The spread of a motion given at the markers (mesh mm) over every vertex: per vertex
  // s x (thin plate) + (1 - s) x Field, s = options().plate_share x the vertex's plate mask. Both
  // interpolate the used markers (up to the regularisation), so the blend does too. The thin plate
  // needs 5 used markers that span 3-D (else Field alone) and is bounded like Field (no vertex moves
  // more than bound_factor x the largest marker motion). Throws facecap::Error for wrong sizes.
  std::vector<Eigen::Vector3f> MotionField(const std::vector<Eigen::Vector3d>& motion_mm,
                                           const std::vector<bool>& used) const;

  // Per vertex, the factor on plate_share (clamped to 0..1, NaN -> 0; empty: 1 everywhere). The
  // pipeline passes 1 - the jaw's weight. Throws facecap::Error for a wrong size.
  void SetPlateMask(std::vector<float> mask);

  const CorrectiveOptions& options() const { return options_; }
  double radius_mm() const { return radius_mm_; }
  int marker_count() const { return static_cast<int>(marker_vertices_.size()); }
  // Vertices within the support of at least one marker.
  int SupportedVertexCount() const { return static_cast<int>(vertex_.size()); }

 private:
  double Kernel(double d_mm) const;
  // The markers taking part (used, with a vertex, finite) and the largest of their vectors' lengths.
  std::vector<int> Active(const std::vector<Eigen::Vector3d>& vectors_mm, const std::vector<bool>& used,
                          double* largest) const;
  // The thin plate through `motion_mm` at the active markers: its coefficients (markers, then the affine
  // part's 4 rows); false without 5 markers spanning 3-D.
  bool SolvePlate(const std::vector<int>& active, const std::vector<Eigen::Vector3d>& motion_mm,
                  Eigen::MatrixXf* x) const;
  CorrectiveOptions options_;
  double radius_mm_ = 0;
  int vertex_count_ = 0;
  std::vector<int> marker_vertices_;
  Eigen::MatrixXd marker_kernel_;  // phi(d(m_j, m_k)), markers x markers
  // Per supported vertex (CSR): the markers within reach and their kernel values.
  std::vector<int> vertex_;
  std::vector<int> begin_;
  std::vector<int> marker_;
  std::vector<float> phi_;
  // For a thin-plate motion spread: U(d) = d^2 log d of each vertex's distance to each marker (markers x
  // vertices; d in units of scale_mm_), the markers' U among themselves, and the rest positions for the
  // affine part (centred on centre_mm_, in units of scale_mm_).
  Eigen::MatrixXf vertex_plate_;
  Eigen::MatrixXd marker_plate_;
  Eigen::MatrixXf rest_unit_;  // vertices x 3
  std::vector<float> plate_mask_;
  Eigen::Vector3d centre_mm_ = Eigen::Vector3d::Zero();
  double scale_mm_ = 1.0;
};

// Surface distance (mm) along mesh edges (Dijkstra; an upper bound on the geodesic) from one vertex,
// stopping at `max_mm`; vertices farther away (or unreachable) get +infinity.
std::vector<double> SurfaceDistancesFrom(const Mesh& mesh, int vertex, double max_mm);

}  // namespace facecap::perform
