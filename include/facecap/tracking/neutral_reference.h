// The neutral reference (paper, sec. 4): marker positions at rest, in the head frame, averaged
// over the first frames of a take (or frames chosen with the capture-neutral button). Frames are
// first registered to the first one by a rigid fit of their anchors, so head motion during the
// neutral phase does not blur the average; the head frame itself is then the paper's
// construction on the averaged anchors (or, without four anchors, the first frame's camera axes
// turned to the mesh convention, +Y up, +Z towards the camera, origin at the anchors' centre).
#pragma once

#include <Eigen/Core>
#include <array>
#include <optional>
#include <vector>

namespace facecap {

class NeutralReference {
 public:
  // marker_count markers, of which `anchors` (layout indices, >= 3) define the head; frames_needed >= 1.
  // Throws facecap::Error on bad arguments.
  NeutralReference(int marker_count, std::vector<int> anchors, std::optional<std::array<int, 4>> paper_order,
                   int frames_needed);

  // Adds one frame (camera frame, nullopt = not tracked). Frames with fewer than 3 anchors (or,
  // for the first frame, not every anchor) are skipped. Returns true when this frame completed it.
  bool Add(const std::vector<std::optional<Eigen::Vector3d>>& points_in_camera);
  void Restart(int frames_needed);  // discards what was collected

  bool ready() const { return ready_; }
  int frames_collected() const { return frames_; }
  int frames_needed() const { return frames_needed_; }
  // Per marker, neutral position in the head frame (mm); NaN for a marker never seen. Valid when ready().
  const std::vector<Eigen::Vector3d>& neutral_in_head() const { return neutral_in_head_; }
  std::vector<Eigen::Vector3d> AnchorsInHead() const;  // in the order of `anchors`

 private:
  int marker_count_;
  std::vector<int> anchors_;
  std::optional<std::array<int, 4>> paper_order_;
  int frames_needed_;
  int frames_ = 0;
  bool ready_ = false;
  std::vector<Eigen::Vector3d> ref_anchors_;  // anchors of the first frame, camera frame
  std::vector<Eigen::Vector3d> sum_;
  std::vector<int> count_;
  std::vector<Eigen::Vector3d> neutral_in_head_;
};

}  // namespace facecap
