#include "facecap/perform/actor_rig_fit.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>

#include "facecap/core/error.h"
#include "facecap/perform/face_ik_model.h"
#include "facecap/perform/muscle_ik.h"

namespace facecap::perform {

bool ActorFitOptions::IsValid(std::string* error) const {
  auto fail = [&](const char* why) {
    if (error) *error = why;
    return false;
  };
  if (outer_iterations < 1) return fail("outer_iterations must be >= 1");
  if (!(max_shift_mm >= 0) || !std::isfinite(max_shift_mm)) return fail("max_shift_mm must be >= 0");
  if (!(shift_sigma_mm > 0) || !(scale_sigma > 0)) return fail("the prior widths must be > 0");
  if (!(min_scale > 0) || !(min_scale <= 1) || !(max_scale >= 1) || !std::isfinite(max_scale))
    return fail("need 0 < min_scale <= 1 <= max_scale");
  if (!(min_activation >= 0)) return fail("min_activation must be >= 0");
  return true;
}

namespace {

// Per muscle: [shift of the bone (linear) or centre (sphincter), 3 | shift of the insertion, 3 |
// zone scale - 1 | fall-off scale - 1]. Zero = the default rig.
using Params = Eigen::Matrix<double, 8, 1>;

face::MuscleRig ApplyParams(const face::MuscleRig& base, const std::vector<Params>& theta) {
  face::MuscleRig rig = base;
  for (size_t k = 0; k < rig.muscles.size(); ++k) {
    face::Muscle& m = rig.muscles[k];
    const Params& t = theta[k];
    if (m.type == face::MuscleType::kLinear) {
      m.bone_mm += t.segment<3>(0).cast<float>();
      m.insertion_mm += t.segment<3>(3).cast<float>();
      m.zone_half_angle_rad = std::min(3.0, m.zone_half_angle_rad * (1.0 + t(6)));
      if (m.IsSheet()) {  // a sheet's zone is its band's width; its normal stays orthogonal to the fibres
        m.sheet_half_width_mm *= 1.0 + t(6);
        const Eigen::Vector3f fibre = (m.insertion_mm - m.bone_mm).normalized();
        m.sheet_normal = (m.sheet_normal - m.sheet_normal.dot(fibre) * fibre).normalized();
      }
      m.falloff_start_mm *= 1.0 + t(7);
      m.falloff_end_mm *= 1.0 + t(7);
    } else if (m.type == face::MuscleType::kSphincter) {
      m.centre_mm += t.segment<3>(0).cast<float>();
      m.semi_axes_mm *= static_cast<float>(1.0 + t(6));
    }
  }
  return rig;
}

// Which parameters of a muscle are free.
std::vector<int> FreeParams(const face::Muscle& m) {
  if (m.type == face::MuscleType::kLinear) return {0, 1, 2, 3, 4, 5, 6, 7};
  if (m.type == face::MuscleType::kSphincter) return {0, 1, 2, 6};
  return {};
}

struct Problem {
  Mesh markers;  // the marker vertices' rest positions, no triangles
  const std::vector<std::vector<Eigen::Vector3d>>& targets;
  std::vector<std::vector<double>> dofs;  // per held expression
};

// Residuals (model - target) over every held expression and seen marker, for a rig.
Eigen::VectorXd Residuals(const Problem& p, const face::MuscleRig& rig) {
  const face::FaceModel model(p.markers, rig);
  std::vector<int> ids(p.markers.VertexCount());
  for (int i = 0; i < p.markers.VertexCount(); ++i) ids[i] = i;
  std::vector<Eigen::Vector3d> r;
  std::vector<Eigen::Vector3f> out;
  for (size_t e = 0; e < p.targets.size(); ++e) {
    model.DeformVertices(p.dofs[e], ids, &out);
    for (size_t j = 0; j < ids.size(); ++j)
      r.push_back(p.targets[e][j].allFinite() ? Eigen::Vector3d(out[j].cast<double>() - p.targets[e][j])
                                              : Eigen::Vector3d::Zero());
  }
  Eigen::VectorXd v(3 * r.size());
  for (size_t i = 0; i < r.size(); ++i) v.segment<3>(3 * i) = r[i];
  return v;
}

// IK for every held expression with a rig (from rest, no head-frame refinement: the targets are in
// the mesh frame). Returns the RMS residual over the seen markers.
double SolveAll(Problem* p, const face::MuscleRig& rig) {
  const face::FaceModel model(p->markers, rig);
  const FaceIkModel ik(model);
  IkOptions o;
  o.refine_head_frame = false;
  o.max_iterations = 60;
  double sum = 0;
  int count = 0;
  p->dofs.assign(p->targets.size(), {});
  for (size_t e = 0; e < p->targets.size(); ++e) {
    IkProblem problem;
    for (int j = 0; j < p->markers.VertexCount(); ++j) {
      problem.vertices.push_back(j);
      const bool seen = p->targets[e][j].allFinite();
      problem.targets_mm.push_back(seen ? p->targets[e][j] : Eigen::Vector3d::Zero());
      problem.weights.push_back(seen ? 1.0 : 0.0);
    }
    Eigen::VectorXd x = ik.RestDofs();
    const IkSummary s = SolveMuscleIk(ik, problem, o, &x);
    p->dofs[e] = ToStdVector(x);
    for (double r : s.residual_mm)
      if (std::isfinite(r)) sum += r * r, ++count;
  }
  return count ? std::sqrt(sum / count) : 0.0;
}

}  // namespace

face::MuscleRig FitRigToActor(const face::FaceModel& model, const std::vector<int>& marker_vertices,
                              const std::vector<std::vector<Eigen::Vector3d>>& held_targets_mm,
                              const ActorFitOptions& options, ActorFitSummary* summary) {
  std::string why;
  if (!options.IsValid(&why)) throw Error("actor rig fit: " + why);
  if (held_targets_mm.empty()) throw Error("actor rig fit: no held expression to fit to");
  if (marker_vertices.size() < 3) throw Error("actor rig fit: need at least 3 markers");
  Problem p{Mesh{}, held_targets_mm, {}};
  for (int v : marker_vertices) {
    if (v < 0 || v >= model.rest().VertexCount())
      throw Error("actor rig fit: marker vertex " + std::to_string(v) + " is not on the mesh");
    p.markers.positions_mm.push_back(model.rest().positions_mm[v]);
  }
  for (size_t e = 0; e < held_targets_mm.size(); ++e)
    if (held_targets_mm[e].size() != marker_vertices.size())
      throw Error("actor rig fit: held expression " + std::to_string(e) + " has " +
                  std::to_string(held_targets_mm[e].size()) + " targets for " + std::to_string(marker_vertices.size()) +
                  " markers");
  const face::MuscleRig& base = model.rig();
  const int muscles = static_cast<int>(base.muscles.size());
  std::vector<Params> theta(muscles, Params::Zero());
  ActorFitSummary s;
  s.initial_rms_mm = SolveAll(&p, base);
  double rms = s.initial_rms_mm;
  // Prior weights: |r|^2 is summed over 3 coordinates per marker per expression.
  const double n_obs = static_cast<double>(held_targets_mm.size() * marker_vertices.size());
  Params prior;
  prior << Eigen::Vector3d::Constant(1.0 / (options.shift_sigma_mm * options.shift_sigma_mm)),
      Eigen::Vector3d::Constant(1.0 / (options.shift_sigma_mm * options.shift_sigma_mm)),
      1.0 / (options.scale_sigma * options.scale_sigma), 1.0 / (options.scale_sigma * options.scale_sigma);
  prior *= n_obs / std::max(1, muscles);
  Params lo, hi;
  lo << Eigen::Vector3d::Constant(-options.max_shift_mm), Eigen::Vector3d::Constant(-options.max_shift_mm),
      options.min_scale - 1, options.min_scale - 1;
  hi << Eigen::Vector3d::Constant(options.max_shift_mm), Eigen::Vector3d::Constant(options.max_shift_mm),
      options.max_scale - 1, options.max_scale - 1;
  std::vector<char> fitted(muscles, 0);
  for (int it = 0; it < options.outer_iterations; ++it) {
    for (int k = 0; k < muscles; ++k) {
      double activation = 0;
      for (const auto& d : p.dofs) activation = std::max(activation, std::abs(d[k]));
      const std::vector<int> free = FreeParams(base.muscles[k]);
      if (activation < options.min_activation || free.empty()) continue;
      auto cost_of = [&](const std::vector<Params>& th) {
        const Eigen::VectorXd r = Residuals(p, ApplyParams(base, th));
        return r.squaredNorm() + th[k].cwiseProduct(th[k]).dot(prior);
      };
      const Eigen::VectorXd r0 = Residuals(p, ApplyParams(base, theta));
      const double cost0 = r0.squaredNorm() + theta[k].cwiseProduct(theta[k]).dot(prior);
      Eigen::MatrixXd J(r0.size(), free.size());
      for (size_t f = 0; f < free.size(); ++f) {
        std::vector<Params> th = theta;
        const double h = free[f] < 6 ? 0.05 : 0.005;
        th[k](free[f]) += h;
        J.col(f) = (Residuals(p, ApplyParams(base, th)) - r0) / h;
      }
      const int nf = static_cast<int>(free.size());
      Eigen::MatrixXd H = J.transpose() * J;
      Eigen::VectorXd g = J.transpose() * r0;
      for (int f = 0; f < nf; ++f) {
        H(f, f) += prior(free[f]);
        g(f) += prior(free[f]) * theta[k](free[f]);
      }
      double damping = 1e-3 * std::max(1.0, H.diagonal().maxCoeff());
      for (int attempt = 0; attempt < 4; ++attempt, damping *= 10) {
        Eigen::MatrixXd A = H;
        A.diagonal().array() += damping;
        const Eigen::VectorXd step = A.ldlt().solve(-g);
        std::vector<Params> th = theta;
        for (int f = 0; f < nf; ++f) th[k](free[f]) = std::clamp(th[k](free[f]) + step(f), lo(free[f]), hi(free[f]));
        try {
          if (cost_of(th) < cost0) {
            theta = th;
            fitted[k] = 1;
            break;
          }
        } catch (const Error&) {
          // a step that makes the rig invalid (e.g. a zone past 180 deg) is rejected
        }
      }
    }
    const double new_rms = SolveAll(&p, ApplyParams(base, theta));
    s.iterations = it + 1;
    const bool stalled = rms - new_rms < 1e-3;
    rms = new_rms;
    if (stalled) {
      s.converged = true;
      s.message = "the residual stopped improving";
      break;
    }
  }
  if (s.message.empty()) s.message = "stopped at the iteration limit";
  s.final_rms_mm = rms;
  s.muscles_fitted = static_cast<int>(std::count(fitted.begin(), fitted.end(), 1));
  face::MuscleRig out = ApplyParams(base, theta);
  out.name = base.name + " (fitted to the actor)";
  out.Validate("actor rig fit");
  if (summary) *summary = s;
  return out;
}

}  // namespace facecap::perform
