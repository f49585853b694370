#include "facecap/tracking/neutral_reference.h"

#include <cmath>

#include "facecap/core/error.h"
#include "facecap/tracking/head_frame.h"

namespace facecap {

NeutralReference::NeutralReference(int marker_count, std::vector<int> anchors,
                                   std::optional<std::array<int, 4>> paper_order, int frames_needed)
    : marker_count_(marker_count),
      anchors_(std::move(anchors)),
      paper_order_(paper_order),
      frames_needed_(frames_needed) {
  if (marker_count_ < 3) throw Error("neutral reference: need at least 3 markers");
  if (anchors_.size() < 3) throw Error("neutral reference: need at least 3 anchors");
  for (int a : anchors_)
    if (a < 0 || a >= marker_count_) throw Error("neutral reference: anchor index out of range");
  if (paper_order_)
    for (int a : *paper_order_)
      if (a < 0 || a >= marker_count_) throw Error("neutral reference: a1..a4 index out of range");
  Restart(frames_needed);
}

void NeutralReference::Restart(int frames_needed) {
  if (frames_needed < 1) throw Error("neutral reference: frames_needed must be >= 1");
  frames_needed_ = frames_needed;
  frames_ = 0;
  ready_ = false;
  ref_anchors_.clear();
  sum_.assign(marker_count_, Eigen::Vector3d::Zero());
  count_.assign(marker_count_, 0);
  neutral_in_head_.assign(marker_count_, Eigen::Vector3d::Constant(std::nan("")));
}

bool NeutralReference::Add(const std::vector<std::optional<Eigen::Vector3d>>& p) {
  if (static_cast<int>(p.size()) != marker_count_)
    throw Error("neutral reference: expected " + std::to_string(marker_count_) + " markers, got " +
                std::to_string(p.size()));
  if (ready_) return false;
  Rigid3d ref_from_cam;
  if (ref_anchors_.empty()) {
    for (int a : anchors_)
      if (!p[a]) return false;
    for (int a : anchors_) ref_anchors_.push_back(*p[a]);
  } else {
    std::vector<Eigen::Vector3d> now, ref;
    for (size_t k = 0; k < anchors_.size(); ++k)
      if (p[anchors_[k]]) now.push_back(*p[anchors_[k]]), ref.push_back(ref_anchors_[k]);
    const auto fit = FitRigid(now, ref);
    if (!fit) return false;
    ref_from_cam = fit->b_from_a;
  }
  for (int i = 0; i < marker_count_; ++i)
    if (p[i]) sum_[i] += ref_from_cam * *p[i], ++count_[i];
  if (++frames_ < frames_needed_) return false;

  std::vector<Eigen::Vector3d> avg(marker_count_, Eigen::Vector3d::Constant(std::nan("")));
  for (int i = 0; i < marker_count_; ++i)
    if (count_[i] > 0) avg[i] = sum_[i] / count_[i];
  std::optional<Rigid3d> ref_from_head;
  if (paper_order_) {
    const auto& o = *paper_order_;
    ref_from_head = HeadFrameFromFourAnchors(avg[o[0]], avg[o[1]], avg[o[2]], avg[o[3]]);
  }
  if (!ref_from_head) {
    Rigid3d h;
    h.R = Eigen::Vector3d(1, -1, -1).asDiagonal();  // mesh axes seen from a camera facing the subject
    h.t_mm.setZero();
    for (int a : anchors_) h.t_mm += avg[a];
    h.t_mm /= anchors_.size();
    ref_from_head = h;
  }
  const Rigid3d head_from_ref = ref_from_head->Inverse();
  for (int i = 0; i < marker_count_; ++i)
    if (count_[i] > 0) neutral_in_head_[i] = head_from_ref * avg[i];
  ready_ = true;
  return true;
}

std::vector<Eigen::Vector3d> NeutralReference::AnchorsInHead() const {
  std::vector<Eigen::Vector3d> out;
  for (int a : anchors_) out.push_back(neutral_in_head_[a]);
  return out;
}

}  // namespace facecap
