// Radial basis function mapping R^3 -> R^3 (paper sec. 6.1):
//   s(x) = p(x) + sum_i lambda_i * w(|x - x_i|),  p linear (affine),
// fitted to point pairs (x_i -> g_i) by least squares with Eigen. Used to carry the neutral markers
// (head frame) onto their mesh vertices, and to warp a muscle rig onto another face mesh.
#pragma once

#include <Eigen/Core>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

namespace facecap::perform {

// The basic function w(r) (Carr et al. 2001; Buhmann 2003).
enum class RbfKernel {
  kBiharmonic,    // r
  kTriharmonic,   // r^3
  kThinPlate,     // r^2 log r
  kGaussian,      // exp(-(r / shape)^2)
  kMultiquadric,  // sqrt(r^2 + shape^2)
};

const char* RbfKernelName(RbfKernel kernel);  // "biharmonic", "triharmonic", "thin_plate", ...
// Parses a kernel name as written by RbfKernelName; nullopt for an unknown name.
std::optional<RbfKernel> ParseRbfKernel(const std::string& name);

// Options for FitRbf.
struct RbfOptions {
  RbfKernel kernel = RbfKernel::kBiharmonic;
  // Width of the Gaussian / multiquadric kernels, mm; 0 = automatic (3x the mean distance of each
  // centre to its nearest neighbour). Ignored by the polyharmonic kernels.
  double shape_mm = 0.0;
  // Smoothing: a value added to the diagonal of the kernel matrix (in the fit's normalised units,
  // see Rbf3d). 0 interpolates the pairs exactly; larger values trade exactness for smoothness.
  double smoothing = 0.0;
  // Points closer than this (mm) count as coincident.
  double coincident_tolerance_mm = 1e-6;
  // Points whose spread off their best-fit plane is below this fraction of their extent count as
  // coplanar (the linear polynomial would then be undetermined).
  double coplanar_tolerance = 1e-6;

  bool IsValid(std::string* error) const;  // false, with a reason, when a value is out of range
};

// What a fit did (STYLE.md: iterative or numeric solves report a Summary).
struct RbfFitSummary {
  bool converged = false;        // the linear system was solved to working precision
  int iterations = 1;            // a direct solve
  double final_cost = 0.0;       // max |s(x_i) - g_i| over the pairs, mm (0 up to rounding
                                 // without smoothing)
  double rms_residual_mm = 0.0;  // RMS of the same
  std::string message;
};

// A fitted RBF. Internally the centres are centred and scaled to unit size (centre_mm_, scale_mm_)
// so the kernel matrix is well conditioned whatever the units; outputs are in the targets' units.
class Rbf3d {
 public:
  Rbf3d() = default;

  // The mapped point s(x).
  Eigen::Vector3d Map(const Eigen::Vector3d& x) const;
  // Maps many points; `out` is resized.
  void Map(const std::vector<Eigen::Vector3d>& x, std::vector<Eigen::Vector3d>* out) const;
  // ds/dx at x (3x3), for carrying directions and lengths through the map.
  Eigen::Matrix3d Jacobian(const Eigen::Vector3d& x) const;

  bool IsFitted() const { return centres_mm_.rows() > 0; }
  int CentreCount() const { return static_cast<int>(centres_mm_.rows()); }
  const RbfOptions& options() const { return options_; }
  double shape_mm() const { return shape_mm_; }  // the resolved width (after "automatic")

  // Serialises the kernel, options, centres and coefficients (archived in the setup file, 6.1).
  nlohmann::json ToJson() const;
  // Reads what ToJson wrote. Throws facecap::Error naming `where` and the bad field.
  static Rbf3d FromJson(const nlohmann::json& j, const std::string& where = "rbf");

 private:
  friend Rbf3d FitRbf(const std::vector<Eigen::Vector3d>&, const std::vector<Eigen::Vector3d>&, const RbfOptions&,
                      RbfFitSummary*);
  double Kernel(double r_normalised) const;
  double KernelDerivative(double r_normalised) const;  // dw/dr

  RbfOptions options_;
  double shape_mm_ = 0.0;  // resolved kernel width, mm
  Eigen::Vector3d centre_mm_ = Eigen::Vector3d::Zero();
  double scale_mm_ = 1.0;                                                     // normalised x = (x - centre) / scale
  Eigen::Matrix<double, Eigen::Dynamic, 3> centres_mm_;                       // x_i (N x 3)
  Eigen::Matrix<double, Eigen::Dynamic, 3> weights_;                          // lambda_i (N x 3)
  Eigen::Matrix<double, 4, 3> affine_ = Eigen::Matrix<double, 4, 3>::Zero();  // p: [1 xn yn zn]
};

// Fits s with s(source_i) ~= target_i. Throws facecap::Error for degenerate input with a message
// naming the problem: fewer than 4 pairs, a size mismatch, a NaN, two coincident source points,
// all source points (nearly) coplanar, or invalid options.
Rbf3d FitRbf(const std::vector<Eigen::Vector3d>& source, const std::vector<Eigen::Vector3d>& target,
             const RbfOptions& options = {}, RbfFitSummary* summary = nullptr);

}  // namespace facecap::perform
