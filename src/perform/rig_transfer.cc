#include "facecap/perform/rig_transfer.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>

#include "facecap/core/error.h"
#include "facecap/core/pick.h"
#include "facecap/perform/static_sphere_fit.h"

namespace facecap::perform {

bool LandmarkPairOptions::IsValid(std::string* error) const {
  for (double v : {grid_step_mm, half_width_mm, above_nose_mm, below_nose_mm, front_depth_mm})
    if (!(v > 0) || !std::isfinite(v)) {
      if (error) *error = "every landmark grid size must be a positive number of mm";
      return false;
    }
  if (grid_step_mm > half_width_mm) {
    if (error) *error = "grid_step_mm must not exceed half_width_mm";
    return false;
  }
  const double rays = ((below_nose_mm + above_nose_mm) / grid_step_mm + 1) * (2 * half_width_mm / grid_step_mm + 1);
  if (!(rays <= 10000)) {  // each ray searches the whole mesh
    if (error) *error = "grid_step_mm is too small for the grid's size: it would cast more than 10000 rays";
    return false;
  }
  return true;
}

namespace {

Eigen::Vector3f NoseTip(const Mesh& m) {
  return *std::max_element(m.positions_mm.begin(), m.positions_mm.end(),
                           [](const Eigen::Vector3f& a, const Eigen::Vector3f& b) { return a.z() < b.z(); });
}

// Mean half-width of the face's front (vertices within `depth` behind the nose tip) in bands at
// several heights around the nose (offsets scaled by `scale`).
double FrontHalfWidth(const Mesh& m, const Eigen::Vector3f& nose, double depth, double scale) {
  double sum = 0;
  int bands = 0;
  for (double dy : {40.0, 20.0, 0.0, -30.0, -60.0}) {
    const double y = nose.y() + scale * dy, half_band = 4.0 * scale;
    float lo = 0, hi = 0;
    bool any = false;
    for (const auto& p : m.positions_mm) {
      if (std::abs(p.y() - y) > half_band || p.z() < nose.z() - depth) continue;
      lo = any ? std::min(lo, p.x()) : p.x();
      hi = any ? std::max(hi, p.x()) : p.x();
      any = true;
    }
    if (any) {
      sum += 0.5 * (hi - lo);
      ++bands;
    }
  }
  return bands ? sum / bands : 0.0;
}

}  // namespace

LandmarkPairs FindLandmarkPairs(const Mesh& source, const Mesh& target, const LandmarkPairOptions& o) {
  std::string why;
  if (!o.IsValid(&why)) throw Error("landmark pairs: " + why);
  if (source.positions_mm.empty() || source.triangles.empty()) throw Error("landmark pairs: the source mesh is empty");
  if (target.positions_mm.empty() || target.triangles.empty()) throw Error("landmark pairs: the target mesh is empty");
  LandmarkPairs out;
  const Eigen::Vector3f ns = NoseTip(source), nt = NoseTip(target);
  out.source_nose_mm = ns.cast<double>();
  out.target_nose_mm = nt.cast<double>();
  const double ws = FrontHalfWidth(source, ns, o.front_depth_mm, 1.0);
  if (!(ws > 0)) throw Error("landmark pairs: the source mesh has no front around its nose tip");
  double s = 1.0;
  for (int it = 0; it < 4; ++it) {  // the front depth scales with the face: iterate
    const double wt = FrontHalfWidth(target, nt, o.front_depth_mm * s, s);
    if (!(wt > 0)) throw Error("landmark pairs: the target mesh has no front around its nose tip");
    s = wt / ws;
  }
  out.scale = s;
  const Eigen::Vector3f down(0, 0, -1);
  // Integer grid counters: accumulated float steps drift (clang-tidy security.FloatLoopCounter).
  const int rows = static_cast<int>(std::floor((o.below_nose_mm + o.above_nose_mm) / o.grid_step_mm + 1e-9));
  const int columns = static_cast<int>(std::floor(2.0 * o.half_width_mm / o.grid_step_mm + 1e-9));
  for (int row = 0; row <= rows; ++row)
    for (int column = 0; column <= columns; ++column) {
      const double dy = -o.below_nose_mm + row * o.grid_step_mm;
      const double dx = -o.half_width_mm + column * o.grid_step_mm;
      const Eigen::Vector3f from_s(ns.x() + static_cast<float>(dx), ns.y() + static_cast<float>(dy), ns.z() + 50.f);
      const Eigen::Vector3f from_t(nt.x() + static_cast<float>(s * dx), nt.y() + static_cast<float>(s * dy),
                                   nt.z() + static_cast<float>(50.0 * s));
      const auto hs = PickVertex(source.positions_mm, source.triangles, from_s, down);
      const auto ht = PickVertex(target.positions_mm, target.triangles, from_t, down);
      if (!hs || !ht) continue;
      // Keep the front of the face only (not the ears, neck or far side of the head).
      if (hs->point_mm.z() < ns.z() - o.front_depth_mm * 1.5 || ht->point_mm.z() < nt.z() - o.front_depth_mm * 1.5 * s)
        continue;
      out.source_mm.push_back(hs->point_mm.cast<double>());
      out.target_mm.push_back(ht->point_mm.cast<double>());
    }
  if (out.source_mm.size() < 8)
    throw Error("landmark pairs: only " + std::to_string(out.source_mm.size()) +
                " rays hit the front of both faces (are both meshes facing +Z with +Y up?)");
  for (const auto* set : {&out.source_mm, &out.target_mm}) {
    Eigen::MatrixXd m(set->size(), 3);
    for (size_t i = 0; i < set->size(); ++i) m.row(i) = (*set)[i].transpose();
    m.rowwise() -= m.colwise().mean();
    const Eigen::Vector3d sv = Eigen::JacobiSVD<Eigen::MatrixXd>(m).singularValues();
    if (!(sv(2) > 1e-3 * sv(0)))
      throw Error(std::string("landmark pairs: the ") + (set == &out.source_mm ? "source" : "target") +
                  " mesh's front is flat; a face has depth");
  }
  return out;
}

face::MuscleRig TransferRig(const face::MuscleRig& rig, const std::vector<Eigen::Vector3d>& source_mm,
                            const std::vector<Eigen::Vector3d>& target_mm, const RbfOptions& options,
                            RbfFitSummary* summary) {
  const Rbf3d rbf = FitRbf(source_mm, target_mm, options, summary);
  return face::WarpRig(
      rig, [&rbf](const Eigen::Vector3f& p) -> Eigen::Vector3f { return rbf.Map(p.cast<double>()).cast<float>(); });
}

face::MuscleRig TransferRigToMesh(const face::MuscleRig& rig, const Mesh& source, const Mesh& target,
                                  LandmarkPairs* pairs) {
  LandmarkPairs p = FindLandmarkPairs(source, target);
  RbfOptions options;
  options.kernel = RbfKernel::kBiharmonic;
  options.smoothing = 0.01;  // the two faces' features never agree exactly
  face::MuscleRig out = TransferRig(rig, p.source_mm, p.target_mm, options);
  out.name = rig.name + " (transferred)";
  FitStaticSpheresToMesh(&out, target);  // pin the target's own eyeballs, never its skin
  if (pairs) *pairs = std::move(p);
  return out;
}

}  // namespace facecap::perform
