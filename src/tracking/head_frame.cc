#include "facecap/tracking/head_frame.h"

#include <Eigen/Dense>
#include <cmath>
#include <cstdio>

#include "facecap/core/error.h"

namespace facecap {

const char* HeadFrameMethodName(HeadFrameMethod method) {
  return method == HeadFrameMethod::kPaperAnchors ? "paper" : "rigid";
}

HeadFrameMethod HeadFrameMethodFromName(const std::string& name) {
  if (name == "paper") return HeadFrameMethod::kPaperAnchors;
  if (name == "rigid") return HeadFrameMethod::kRigidFit;
  throw Error("unknown head frame method '" + name + "' (expected paper or rigid)");
}

std::optional<Rigid3d> HeadFrameFromFourAnchors(const Eigen::Vector3d& a1, const Eigen::Vector3d& a2,
                                                const Eigen::Vector3d& a3, const Eigen::Vector3d& a4) {
  const Eigen::Vector3d d24 = a2 - a4, d13 = a3 - a1;
  if (d24.norm() < 1e-9 || d13.norm() < 1e-9) return std::nullopt;
  const Eigen::Vector3d r1 = d24.normalized();
  Eigen::Vector3d r3 = r1.cross(d13.normalized());
  if (r3.norm() < 1e-6) return std::nullopt;  // a3 - a1 parallel to r1
  r3.normalize();
  const Eigen::Vector3d r2 = r3.cross(r1);  // right-handed (see the header)
  Rigid3d camera_from_head;
  camera_from_head.R.col(0) = r1;
  camera_from_head.R.col(1) = r2;
  camera_from_head.R.col(2) = r3;
  camera_from_head.t_mm = (a1 + a2 + a3 + a4) / 4.0;
  return camera_from_head;
}

std::optional<std::array<int, 4>> PaperAnchorOrder(const MarkerLayout& layout) {
  const std::vector<int> anchors = layout.AnchorIndices();
  if (anchors.size() != 4) return std::nullopt;
  const auto a1 = layout.IndexOf("nose_base"), a2 = layout.IndexOf("eye_outer_l"), a3 = layout.IndexOf("forehead"),
             a4 = layout.IndexOf("eye_outer_r");
  if (a1 && a2 && a3 && a4 && layout.markers[*a1].anchor && layout.markers[*a2].anchor && layout.markers[*a3].anchor &&
      layout.markers[*a4].anchor)
    return std::array<int, 4>{*a1, *a2, *a3, *a4};
  // By geometry: the widest pair in X are the eye corners.
  int best_i = 0, best_j = 1;
  double best = -1;
  for (int i = 0; i < 4; ++i)
    for (int j = i + 1; j < 4; ++j) {
      const double dx =
          std::abs(layout.markers[anchors[i]].position_mm.x() - layout.markers[anchors[j]].position_mm.x());
      if (dx > best) best = dx, best_i = i, best_j = j;
    }
  int left = anchors[best_i], right = anchors[best_j];
  if (layout.markers[left].position_mm.x() < layout.markers[right].position_mm.x()) std::swap(left, right);
  std::vector<int> rest;
  for (int k = 0; k < 4; ++k)
    if (k != best_i && k != best_j) rest.push_back(anchors[k]);
  int top = rest[0], bottom = rest[1];
  if (layout.markers[top].position_mm.y() < layout.markers[bottom].position_mm.y()) std::swap(top, bottom);
  return std::array<int, 4>{bottom, left, top, right};
}

std::optional<RigidFit> FitRigid(const std::vector<Eigen::Vector3d>& a, const std::vector<Eigen::Vector3d>& b) {
  if (a.size() != b.size())
    throw Error("rigid fit: " + std::to_string(a.size()) + " source points but " + std::to_string(b.size()) +
                " target points");
  const int n = static_cast<int>(a.size());
  if (n < 3) return std::nullopt;
  Eigen::Vector3d ca = Eigen::Vector3d::Zero(), cb = Eigen::Vector3d::Zero();
  for (int i = 0; i < n; ++i) ca += a[i], cb += b[i];
  ca /= n;
  cb /= n;
  Eigen::Matrix3d H = Eigen::Matrix3d::Zero(), Ca = Eigen::Matrix3d::Zero();
  for (int i = 0; i < n; ++i) {
    H += (a[i] - ca) * (b[i] - cb).transpose();
    Ca += (a[i] - ca) * (a[i] - ca).transpose();
  }
  // Collinear sources leave the rotation about their line undetermined.
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(Ca);
  if (es.eigenvalues()(1) < 1e-6 * std::max(1.0, es.eigenvalues()(2))) return std::nullopt;
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(H, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d D = Eigen::Matrix3d::Identity();
  if ((svd.matrixV() * svd.matrixU().transpose()).determinant() < 0) D(2, 2) = -1;
  RigidFit fit;
  fit.b_from_a.R = svd.matrixV() * D * svd.matrixU().transpose();
  fit.b_from_a.t_mm = cb - fit.b_from_a.R * ca;
  double ss = 0;
  for (int i = 0; i < n; ++i) {
    const double r = (b[i] - fit.b_from_a * a[i]).norm();
    fit.residuals_mm.push_back(r);
    ss += r * r;
  }
  fit.rms_mm = std::sqrt(ss / n);
  return fit;
}

void HeadPoseOptions::Check() const {
  if (!(slide_warning_mm > 0)) throw Error("head pose: slide_warning_mm must be positive");
}

std::optional<HeadPose> EstimateHeadPose(const std::vector<std::optional<Eigen::Vector3d>>& anchors,
                                         const std::vector<Eigen::Vector3d>& neutral_in_head,
                                         const std::array<int, 4>* paper_order, const std::vector<std::string>& names,
                                         const HeadPoseOptions& options, const std::optional<Rigid3d>& previous) {
  options.Check();
  const int n = static_cast<int>(anchors.size());
  if (static_cast<int>(names.size()) != n) throw Error("head pose: anchor names and positions differ in count");
  HeadPose pose;
  pose.anchor_residual_mm.assign(n, std::nan(""));
  if (options.method == HeadFrameMethod::kPaperAnchors) {
    if (!paper_order) throw Error("head pose: the paper's construction needs the a1..a4 order");
    for (int k : *paper_order)
      if (k < 0 || k >= n) throw Error("head pose: a1..a4 order refers to a missing anchor");
    for (int k : *paper_order)
      if (!anchors[k]) return std::nullopt;
    const auto frame = HeadFrameFromFourAnchors(*anchors[(*paper_order)[0]], *anchors[(*paper_order)[1]],
                                                *anchors[(*paper_order)[2]], *anchors[(*paper_order)[3]]);
    if (!frame) return std::nullopt;
    pose.camera_from_head = *frame;
    // Slide check against the neutral shape, when known: fit rigidly only to measure.
    if (static_cast<int>(neutral_in_head.size()) != n) return pose;
  } else if (static_cast<int>(neutral_in_head.size()) != n) {
    throw Error("head pose: the rigid fit needs one neutral position per anchor");
  }
  std::vector<int> used;
  for (int k = 0; k < n; ++k)
    if (anchors[k]) used.push_back(k);
  auto fit_with = [&](const std::vector<int>& idx) -> std::optional<RigidFit> {
    std::vector<Eigen::Vector3d> a, b;
    for (int k : idx) a.push_back(neutral_in_head[k]), b.push_back(*anchors[k]);
    return FitRigid(a, b);
  };
  std::optional<RigidFit> fit = fit_with(used);
  if (!fit) {
    if (options.method == HeadFrameMethod::kRigidFit) return std::nullopt;
    return pose;
  }
  // With >= 4 anchors, leave each out in turn. A candidate is an anchor whose removal leaves a
  // rigid set (rms < half the warning distance) from which it stands off by more than the warning
  // distance. (The worst residual of the fit through all anchors can sit on another anchor: a
  // sliding anchor drags that fit toward itself.) With a previous pose, the fit through all
  // anchors competes too, and the pose nearest the previous one wins; else the most rigid set.
  if (used.size() >= 4) {
    int best = -1;  // position in `used` of the anchor to leave out; -1 = keep them all
    double best_score = previous ? RotationAngleBetween(fit->b_from_a.R, previous->R) : INFINITY;
    double slide = 0;
    std::optional<RigidFit> best_fit;
    for (size_t i = 0; i < used.size(); ++i) {
      std::vector<int> others = used;
      others.erase(others.begin() + static_cast<long>(i));
      std::optional<RigidFit> candidate = fit_with(others);
      if (!candidate || candidate->rms_mm >= 0.5 * options.slide_warning_mm) continue;
      const int k = used[i];
      const double off_mm = (*anchors[k] - candidate->b_from_a * neutral_in_head[k]).norm();
      if (off_mm <= options.slide_warning_mm) continue;
      const double score = previous ? RotationAngleBetween(candidate->b_from_a.R, previous->R) : candidate->rms_mm;
      if (score < best_score) {
        best = static_cast<int>(i);
        best_score = score;
        slide = off_mm;
        best_fit = std::move(candidate);
      }
    }
    if (best >= 0) {
      const int sliding_anchor = used[best];
      pose.sliding.push_back(sliding_anchor);
      char msg[200];
      std::snprintf(msg, sizeof msg, "anchor '%s' slides %.1f mm relative to the other anchors%s",
                    names[sliding_anchor].c_str(), slide,
                    options.drop_sliding_anchor ? " (left out of the head frame)" : "");
      pose.warnings.push_back(msg);
      if (options.drop_sliding_anchor) {
        fit = best_fit;
        used.erase(used.begin() + best);
      }
    }
  }
  for (int k = 0; k < n; ++k)
    if (anchors[k]) pose.anchor_residual_mm[k] = (*anchors[k] - fit->b_from_a * neutral_in_head[k]).norm();
  if (pose.sliding.empty() && used.size() == 3) {
    for (int k : used)
      if (pose.anchor_residual_mm[k] > options.slide_warning_mm) {
        char msg[200];
        std::snprintf(msg, sizeof msg, "anchors do not fit rigidly (%.1f mm at '%s')", pose.anchor_residual_mm[k],
                      names[k].c_str());
        pose.warnings.push_back(msg);
        break;
      }
  }
  if (options.method == HeadFrameMethod::kRigidFit) {
    pose.camera_from_head = fit->b_from_a;
    pose.rms_mm = fit->rms_mm;
  }
  return pose;
}

}  // namespace facecap
