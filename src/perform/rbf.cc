#include "facecap/perform/rbf.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>

#include "facecap/core/error.h"

namespace facecap::perform {
namespace {

std::string Num(double v) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%.6g", v);
  return buf;
}

// Automatic Gaussian / multiquadric width: this many mean nearest-neighbour distances (a width
// near the spacing leaves dips between centres; 3x interpolated a smooth warp to ~0.15 mm).
constexpr double kAutoShapeFactor = 3.0;

bool AllFinite(const Eigen::Vector3d& v) { return v.allFinite(); }

}  // namespace

const char* RbfKernelName(RbfKernel kernel) {
  switch (kernel) {
    case RbfKernel::kBiharmonic: return "biharmonic";
    case RbfKernel::kTriharmonic: return "triharmonic";
    case RbfKernel::kThinPlate: return "thin_plate";
    case RbfKernel::kGaussian: return "gaussian";
    case RbfKernel::kMultiquadric: return "multiquadric";
  }
  return "?";
}

std::optional<RbfKernel> ParseRbfKernel(const std::string& name) {
  for (RbfKernel k : {RbfKernel::kBiharmonic, RbfKernel::kTriharmonic, RbfKernel::kThinPlate, RbfKernel::kGaussian,
                      RbfKernel::kMultiquadric})
    if (name == RbfKernelName(k)) return k;
  return std::nullopt;
}

bool RbfOptions::IsValid(std::string* error) const {
  auto fail = [&](const std::string& why) {
    if (error) *error = why;
    return false;
  };
  if (!(shape_mm >= 0) || !std::isfinite(shape_mm))
    return fail("shape_mm must be >= 0 (0 = automatic), got " + Num(shape_mm));
  if (!(smoothing >= 0) || !std::isfinite(smoothing)) return fail("smoothing must be >= 0, got " + Num(smoothing));
  if (!(coincident_tolerance_mm >= 0) || !std::isfinite(coincident_tolerance_mm))
    return fail("coincident_tolerance_mm must be >= 0, got " + Num(coincident_tolerance_mm));
  if (!(coplanar_tolerance >= 0) || !(coplanar_tolerance < 1))
    return fail("coplanar_tolerance must be in [0, 1), got " + Num(coplanar_tolerance));
  return true;
}

double Rbf3d::Kernel(double r) const {
  const double c = shape_mm_ / scale_mm_;  // normalised width
  switch (options_.kernel) {
    case RbfKernel::kBiharmonic: return r;
    case RbfKernel::kTriharmonic: return r * r * r;
    case RbfKernel::kThinPlate: return r > 0 ? r * r * std::log(r) : 0.0;
    case RbfKernel::kGaussian: return std::exp(-(r * r) / (c * c));
    case RbfKernel::kMultiquadric: return std::sqrt(r * r + c * c);
  }
  return 0.0;
}

double Rbf3d::KernelDerivative(double r) const {
  const double c = shape_mm_ / scale_mm_;
  switch (options_.kernel) {
    case RbfKernel::kBiharmonic: return 1.0;
    case RbfKernel::kTriharmonic: return 3.0 * r * r;
    case RbfKernel::kThinPlate: return r > 0 ? r * (2.0 * std::log(r) + 1.0) : 0.0;
    case RbfKernel::kGaussian: return -2.0 * r / (c * c) * std::exp(-(r * r) / (c * c));
    case RbfKernel::kMultiquadric: return r / std::sqrt(r * r + c * c);
  }
  return 0.0;
}

Eigen::Vector3d Rbf3d::Map(const Eigen::Vector3d& x) const {
  if (!IsFitted()) throw Error("RBF: Map called before the RBF was fitted");
  const Eigen::Vector3d xn = (x - centre_mm_) / scale_mm_;
  Eigen::Vector3d out = affine_.row(0).transpose() + affine_.bottomRows<3>().transpose() * xn;
  const int n = CentreCount();
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector3d ci = (centres_mm_.row(i).transpose() - centre_mm_) / scale_mm_;
    out += Kernel((xn - ci).norm()) * weights_.row(i).transpose();
  }
  return out;
}

void Rbf3d::Map(const std::vector<Eigen::Vector3d>& x, std::vector<Eigen::Vector3d>* out) const {
  out->resize(x.size());
  for (size_t k = 0; k < x.size(); ++k) (*out)[k] = Map(x[k]);
}

Eigen::Matrix3d Rbf3d::Jacobian(const Eigen::Vector3d& x) const {
  if (!IsFitted()) throw Error("RBF: Jacobian called before the RBF was fitted");
  const Eigen::Vector3d xn = (x - centre_mm_) / scale_mm_;
  // d out / d xn, then chain with d xn / dx = 1 / scale.
  Eigen::Matrix3d J = affine_.bottomRows<3>().transpose();
  const int n = CentreCount();
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector3d d = xn - (centres_mm_.row(i).transpose() - centre_mm_) / scale_mm_;
    const double r = d.norm();
    if (r <= 0) continue;  // the cone point of r (and flat point of the others): take 0
    J += weights_.row(i).transpose() * (KernelDerivative(r) / r * d).transpose();
  }
  return J / scale_mm_;
}

Rbf3d FitRbf(const std::vector<Eigen::Vector3d>& source, const std::vector<Eigen::Vector3d>& target,
             const RbfOptions& options, RbfFitSummary* summary) {
  std::string why;
  if (!options.IsValid(&why)) throw Error("RBF options: " + why);
  const int n = static_cast<int>(source.size());
  if (source.size() != target.size())
    throw Error("RBF: " + std::to_string(source.size()) + " source points but " + std::to_string(target.size()) +
                " target points; they must pair up");
  if (n < 4)
    throw Error(
        "RBF: needs at least 4 point pairs (a linear polynomial has 4 coefficients per "
        "axis), got " +
        std::to_string(n));
  for (int i = 0; i < n; ++i) {
    if (!AllFinite(source[i])) throw Error("RBF: source point " + std::to_string(i) + " is NaN or infinite");
    if (!AllFinite(target[i])) throw Error("RBF: target point " + std::to_string(i) + " is NaN or infinite");
  }
  for (int i = 0; i < n; ++i)
    for (int j = i + 1; j < n; ++j)
      if ((source[i] - source[j]).norm() <= options.coincident_tolerance_mm)
        throw Error("RBF: source points " + std::to_string(i) + " and " + std::to_string(j) + " coincide (" +
                    Num((source[i] - source[j]).norm()) + " mm apart); each point must be distinct");

  Rbf3d rbf;
  rbf.options_ = options;
  rbf.centres_mm_.resize(n, 3);
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (int i = 0; i < n; ++i) {
    rbf.centres_mm_.row(i) = source[i].transpose();
    mean += source[i];
  }
  mean /= n;
  Eigen::MatrixXd centred = rbf.centres_mm_.rowwise() - mean.transpose();
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(centred);
  const Eigen::Vector3d sv = svd.singularValues();
  if (!(sv(0) > 0) || sv(2) <= options.coplanar_tolerance * sv(0)) {
    const double spread_mm = sv(2) / std::sqrt(static_cast<double>(n));
    throw Error("RBF: the " + std::to_string(n) + " source points are " +
                std::string(sv(1) <= options.coplanar_tolerance * sv(0) ? "collinear" : "coplanar") +
                " (RMS distance off their best plane " + Num(spread_mm) +
                " mm); the linear part needs points spread in 3D");
  }
  rbf.centre_mm_ = mean;
  rbf.scale_mm_ = std::max(centred.rowwise().norm().maxCoeff(), 1e-12);

  // Normalised centres, resolved kernel width.
  Eigen::MatrixXd xn = centred / rbf.scale_mm_;
  if (options.kernel == RbfKernel::kGaussian || options.kernel == RbfKernel::kMultiquadric) {
    if (options.shape_mm > 0) {
      rbf.shape_mm_ = options.shape_mm;
    } else {
      double sum = 0;
      for (int i = 0; i < n; ++i) {
        double best = std::numeric_limits<double>::infinity();
        for (int j = 0; j < n; ++j)
          if (j != i) best = std::min(best, (source[i] - source[j]).norm());
        sum += best;
      }
      rbf.shape_mm_ = kAutoShapeFactor * sum / n;
    }
  }

  // [Phi + smoothing I, P; P^T, 0] [lambda; c] = [g; 0]   (the standard RBF system, Carr 2001).
  const int m = n + 4;
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(m, m);
  for (int i = 0; i < n; ++i) {
    for (int j = i; j < n; ++j) {
      const double v = rbf.Kernel((xn.row(i) - xn.row(j)).norm());
      A(i, j) = v;
      A(j, i) = v;
    }
    A(i, i) += options.smoothing;
    A(i, n) = 1.0;
    A(n, i) = 1.0;
    for (int k = 0; k < 3; ++k) {
      A(i, n + 1 + k) = xn(i, k);
      A(n + 1 + k, i) = xn(i, k);
    }
  }
  Eigen::MatrixXd b = Eigen::MatrixXd::Zero(m, 3);
  for (int i = 0; i < n; ++i) b.row(i) = target[i].transpose();

  // Least squares (the paper: "solved using standard least-squares estimation"); a rank-revealing
  // QR copes with the indefinite saddle-point matrix.
  Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(A);
  const Eigen::MatrixXd sol = qr.solve(b);
  rbf.weights_ = sol.topRows(n);
  rbf.affine_ = sol.bottomRows<4>();

  RbfFitSummary s;
  s.converged = sol.allFinite() && qr.rank() == m;
  double max_err = 0, sum_sq = 0;
  if (sol.allFinite()) {
    for (int i = 0; i < n; ++i) {
      const double e = (rbf.Map(source[i]) - target[i]).norm();
      max_err = std::max(max_err, e);
      sum_sq += e * e;
    }
  }
  s.final_cost = sol.allFinite() ? max_err : std::numeric_limits<double>::infinity();
  s.rms_residual_mm = std::sqrt(sum_sq / n);
  s.message = s.converged ? "solved " + std::to_string(n) + " pairs with the " +
                                std::string(RbfKernelName(options.kernel)) + " kernel"
                          : "the RBF system is rank deficient (rank " + std::to_string(qr.rank()) + " of " +
                                std::to_string(m) + "); the fit is a least-squares compromise";
  if (!sol.allFinite()) throw Error("RBF: the fit produced non-finite coefficients (" + s.message + ")");
  if (summary) *summary = s;
  return rbf;
}

nlohmann::json Rbf3d::ToJson() const {
  nlohmann::json j;
  j["kernel"] = RbfKernelName(options_.kernel);
  j["shape_mm"] = shape_mm_;
  j["smoothing"] = options_.smoothing;
  j["centre_mm"] = {centre_mm_.x(), centre_mm_.y(), centre_mm_.z()};
  j["scale_mm"] = scale_mm_;
  nlohmann::json centres = nlohmann::json::array(), weights = nlohmann::json::array();
  for (int i = 0; i < CentreCount(); ++i) {
    centres.push_back({centres_mm_(i, 0), centres_mm_(i, 1), centres_mm_(i, 2)});
    weights.push_back({weights_(i, 0), weights_(i, 1), weights_(i, 2)});
  }
  j["centres_mm"] = centres;
  j["weights"] = weights;
  nlohmann::json affine = nlohmann::json::array();
  for (int r = 0; r < 4; ++r) affine.push_back({affine_(r, 0), affine_(r, 1), affine_(r, 2)});
  j["affine"] = affine;
  return j;
}

namespace {

Eigen::Vector3d ReadVec3(const nlohmann::json& j, const std::string& where) {
  if (!j.is_array() || j.size() != 3) throw Error(where + ": expected an array of 3 numbers");
  Eigen::Vector3d v;
  for (int k = 0; k < 3; ++k) {
    if (!j[k].is_number()) throw Error(where + ": element " + std::to_string(k) + " is not a number");
    v(k) = j[k].get<double>();
  }
  if (!v.allFinite()) throw Error(where + ": NaN or infinite value");
  return v;
}

double ReadNumber(const nlohmann::json& j, const char* key, const std::string& where) {
  if (!j.contains(key)) throw Error(where + "." + key + ": missing");
  if (!j[key].is_number()) throw Error(where + "." + key + ": not a number");
  return j[key].get<double>();
}

}  // namespace

Rbf3d Rbf3d::FromJson(const nlohmann::json& j, const std::string& where) {
  if (!j.is_object()) throw Error(where + ": expected an object");
  Rbf3d rbf;
  if (!j.contains("kernel") || !j["kernel"].is_string()) throw Error(where + ".kernel: missing or not a string");
  const auto kernel = ParseRbfKernel(j["kernel"].get<std::string>());
  if (!kernel)
    throw Error(where + ".kernel: unknown kernel '" + j["kernel"].get<std::string>() +
                "' (biharmonic, triharmonic, thin_plate, gaussian, multiquadric)");
  rbf.options_.kernel = *kernel;
  rbf.shape_mm_ = ReadNumber(j, "shape_mm", where);
  rbf.options_.shape_mm = rbf.shape_mm_;
  rbf.options_.smoothing = ReadNumber(j, "smoothing", where);
  rbf.scale_mm_ = ReadNumber(j, "scale_mm", where);
  if (!(rbf.scale_mm_ > 0)) throw Error(where + ".scale_mm: must be > 0");
  if ((*kernel == RbfKernel::kGaussian || *kernel == RbfKernel::kMultiquadric) && !(rbf.shape_mm_ > 0))
    throw Error(where + ".shape_mm: must be > 0 for the " + RbfKernelName(*kernel) + " kernel");
  if (!j.contains("centre_mm")) throw Error(where + ".centre_mm: missing");
  rbf.centre_mm_ = ReadVec3(j["centre_mm"], where + ".centre_mm");
  for (const char* key : {"centres_mm", "weights", "affine"})
    if (!j.contains(key) || !j[key].is_array()) throw Error(where + "." + key + ": missing or not an array");
  const auto& c = j["centres_mm"];
  const auto& w = j["weights"];
  if (c.size() < 4) throw Error(where + ".centres_mm: needs at least 4 centres, has " + std::to_string(c.size()));
  if (w.size() != c.size())
    throw Error(where + ".weights: " + std::to_string(w.size()) + " rows for " + std::to_string(c.size()) + " centres");
  if (j["affine"].size() != 4) throw Error(where + ".affine: expected 4 rows");
  const int n = static_cast<int>(c.size());
  rbf.centres_mm_.resize(n, 3);
  rbf.weights_.resize(n, 3);
  for (int i = 0; i < n; ++i) {
    rbf.centres_mm_.row(i) = ReadVec3(c[i], where + ".centres_mm[" + std::to_string(i) + "]").transpose();
    rbf.weights_.row(i) = ReadVec3(w[i], where + ".weights[" + std::to_string(i) + "]").transpose();
  }
  for (int r = 0; r < 4; ++r)
    rbf.affine_.row(r) = ReadVec3(j["affine"][r], where + ".affine[" + std::to_string(r) + "]").transpose();
  return rbf;
}

}  // namespace facecap::perform
