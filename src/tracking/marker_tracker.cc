#include "facecap/tracking/marker_tracker.h"

#include <cmath>
#include <limits>
#include <nlohmann/json.hpp>

#include "facecap/core/error.h"
#include "facecap/tracking/assignment.h"

namespace facecap {

const char* MarkerStatusName(MarkerStatus status) {
  switch (status) {
    case MarkerStatus::kTracked: return "tracked";
    case MarkerStatus::kCarried: return "carried";
    case MarkerStatus::kLost: return "lost";
  }
  return "?";
}

void TrackerOptions::Check() const {
  detection.Check();
  stereo.Check();
  triangulation.Check();
  layout_fit.Check();
  filter.Check();
  head.Check();
  if (!(search_radius_px >= 4)) throw Error("tracker: search_radius_px must be >= 4");
  if (!(reacquire_radius_px >= search_radius_px))
    throw Error("tracker: reacquire_radius_px must be >= search_radius_px");
  if (!(max_jump_px > 0)) throw Error("tracker: max_jump_px must be positive");
  if (!(neighbour_gate_fraction > 0 && neighbour_gate_fraction <= 0.5))
    throw Error("tracker: neighbour_gate_fraction must be in (0, 0.5] so two markers never share a gate");
  if (max_carried_frames < 0) throw Error("tracker: max_carried_frames must be >= 0");
  if (neutral_frames < 1) throw Error("tracker: neutral_frames must be >= 1");
  if (reinitialise_after_lost_frames < 1) throw Error("tracker: reinitialise_after_lost_frames must be >= 1");
}

nlohmann::json TrackerOptions::ToJson() const {
  nlohmann::json j;
  j["search_step"] = detection.search_step;
  j["region_step"] = detection.region_step;
  j["region_dense_half_px"] = detection.region_dense_half_px;
  j["median_filter"] = detection.median_filter;
  j["min_area_px"] = detection.min_area_px;
  j["max_area_px"] = detection.max_area_px;
  j["max_elongation"] = detection.max_elongation;
  j["min_coreless_elongation"] = detection.min_coreless_elongation;
  j["min_fill"] = detection.min_fill;
  j["merge_distance_px"] = detection.merge_distance_px;
  j["centroid"] = detection.weighting == CentroidWeighting::kContrast ? "contrast" : "predicate";
  j["max_epipolar_px"] = stereo.max_epipolar_px;
  j["min_depth_mm"] = stereo.min_depth_mm;
  j["max_depth_mm"] = stereo.max_depth_mm;
  j["filter"] = filter.ToJson();
  j["head_frame"] = HeadFrameMethodName(head.method);
  j["anchor_slide_warning_mm"] = head.slide_warning_mm;
  j["search_radius_px"] = search_radius_px;
  j["reacquire_radius_px"] = reacquire_radius_px;
  j["max_jump_px"] = max_jump_px;
  j["max_carried_frames"] = max_carried_frames;
  j["neutral_frames"] = neutral_frames;
  j["auto_initialise"] = auto_initialise;
  j["region_search"] = region_search;
  return j;
}

TrackerOptions TrackerOptions::FromJson(const nlohmann::json& j, const std::string& source) {
  if (!j.is_object()) throw Error(source + ": tracker options must be a JSON object");
  TrackerOptions o;
  try {
    o.detection.search_step = j.value("search_step", o.detection.search_step);
    o.detection.region_step = j.value("region_step", o.detection.region_step);
    o.detection.region_dense_half_px = j.value("region_dense_half_px", o.detection.region_dense_half_px);
    o.detection.median_filter = j.value("median_filter", o.detection.median_filter);
    o.detection.min_area_px = j.value("min_area_px", o.detection.min_area_px);
    o.detection.max_area_px = j.value("max_area_px", o.detection.max_area_px);
    o.detection.max_elongation = j.value("max_elongation", o.detection.max_elongation);
    o.detection.min_coreless_elongation = j.value("min_coreless_elongation", o.detection.min_coreless_elongation);
    o.detection.min_fill = j.value("min_fill", o.detection.min_fill);
    o.detection.merge_distance_px = j.value("merge_distance_px", o.detection.merge_distance_px);
    const std::string centroid = j.value("centroid", std::string("contrast"));
    if (centroid != "contrast" && centroid != "predicate")
      throw Error("\"centroid\" must be \"contrast\" or \"predicate\"");
    o.detection.weighting = centroid == "contrast" ? CentroidWeighting::kContrast : CentroidWeighting::kPredicate;
    o.stereo.max_epipolar_px = j.value("max_epipolar_px", o.stereo.max_epipolar_px);
    o.stereo.min_depth_mm = j.value("min_depth_mm", o.stereo.min_depth_mm);
    o.stereo.max_depth_mm = j.value("max_depth_mm", o.stereo.max_depth_mm);
    if (j.contains("filter")) o.filter = FilterSettings::FromJson(j["filter"], source + ": filter");
    if (j.contains("head_frame")) o.head.method = HeadFrameMethodFromName(j["head_frame"].get<std::string>());
    o.head.slide_warning_mm = j.value("anchor_slide_warning_mm", o.head.slide_warning_mm);
    o.search_radius_px = j.value("search_radius_px", o.search_radius_px);
    o.reacquire_radius_px = j.value("reacquire_radius_px", o.reacquire_radius_px);
    o.max_jump_px = j.value("max_jump_px", o.max_jump_px);
    o.max_carried_frames = j.value("max_carried_frames", o.max_carried_frames);
    o.neutral_frames = j.value("neutral_frames", o.neutral_frames);
    o.auto_initialise = j.value("auto_initialise", o.auto_initialise);
    o.region_search = j.value("region_search", o.region_search);
    o.Check();
  } catch (const nlohmann::json::exception& e) {
    throw Error(source + ": malformed tracker options (" + e.what() + ")");
  } catch (const Error& e) {
    const std::string what = e.what();
    if (what.rfind(source, 0) == 0) throw;
    throw Error(source + ": " + what);
  }
  return o;
}

MarkerTracker::MarkerTracker(StereoRig rig, MarkerLayout layout, ColourPredicate predicate,
                             TrackerOptions options)
    : rig_(std::move(rig)), layout_(std::move(layout)), predicate_(std::move(predicate)),
      options_(options), detector_(options.detection),
      neutral_(std::max(3, layout_.size()),
               layout_.AnchorIndices().size() >= 3 ? layout_.AnchorIndices() : std::vector<int>{0, 1, 2},
               std::nullopt, options.neutral_frames) {
  options_.Check();
  if (!rig_.left.IsValid() || !rig_.right.IsValid())
    throw Error("tracker: the rig's intrinsics are invalid (focal lengths or image size)");
  layout_.Validate("tracker layout '" + layout_.name + "'");
  if (!predicate_.IsTrained()) throw Error("tracker: the colour predicate is not trained");
  anchors_ = layout_.AnchorIndices();
  for (int a : anchors_) anchor_names_.push_back(layout_.markers[a].name);
  paper_order_ = PaperAnchorOrder(layout_);
  if (paper_order_) {
    std::array<int, 4> in_anchors{};
    for (int k = 0; k < 4; ++k)
      for (size_t a = 0; a < anchors_.size(); ++a)
        if (anchors_[a] == (*paper_order_)[k]) in_anchors[k] = static_cast<int>(a);
    paper_order_in_anchors_ = in_anchors;
  }
  if (options_.head.method == HeadFrameMethod::kPaperAnchors && !paper_order_)
    throw Error("tracker: the paper's head frame needs exactly four anchors in the layout");
  neutral_ = NeutralReference(layout_.size(), anchors_, paper_order_, options_.neutral_frames);
  ResetTemplate();
}

void MarkerTracker::set_predicate(ColourPredicate predicate) {
  if (!predicate.IsTrained()) throw Error("tracker: the colour predicate is not trained");
  predicate_ = std::move(predicate);
}

void MarkerTracker::set_filter(const FilterSettings& filter) {
  filter.Check();
  options_.filter = filter;
  for (State& s : state_) s.filter = PointFilter(options_.filter);
}

void MarkerTracker::ResetTemplate() {
  initialised_ = false;
  all_lost_run_ = 0;
  state_.assign(layout_.size(), State{});
  for (State& s : state_) s.filter = PointFilter(options_.filter);
  stats_.assign(layout_.size(), MarkerStats{});
  last_camera_from_head_.reset();
}

void MarkerTracker::CaptureNeutral(int frames) { neutral_.Restart(frames); }

TrackedFrame MarkerTracker::Process(const StereoFrame& frame) {
  return Process(frame.left, frame.right, frame.index, frame.left_time_s);
}

std::vector<int> MarkerTracker::AssignView(const std::vector<Eigen::Vector2d>& predicted,
                                           const std::vector<MarkerCandidate>& candidates) const {
  const int n = static_cast<int>(predicted.size()), m = static_cast<int>(candidates.size());
  Eigen::MatrixXd cost(n, m);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < m; ++j) cost(i, j) = (candidates[j].centre_px - predicted[i]).norm();
  // Gate of each marker in `rows`: its base, but never halfway to another marker of `rows`, so no
  // candidate is within two gates of the contenders and they cannot swap.
  auto gates_among = [&](const std::vector<int>& rows, bool wide) {
    std::vector<double> gates;
    for (int i : rows) {
      double nearest = std::numeric_limits<double>::infinity();
      for (int k : rows)
        if (k != i) nearest = std::min(nearest, (predicted[k] - predicted[i]).norm());
      const bool lost = state_[i].status == MarkerStatus::kLost;
      const bool tracked = state_[i].status == MarkerStatus::kTracked;
      const double base = lost || (wide && !tracked) ? options_.reacquire_radius_px : options_.max_jump_px;
      gates.push_back(std::max(1.0, std::min(base, options_.neighbour_gate_fraction * nearest)));
    }
    return gates;
  };
  std::vector<int> all(n);
  for (int i = 0; i < n; ++i) all[i] = i;
  std::vector<int> result = SolveGatedAssignment(cost, gates_among(all, false));
  // Second pass (re-acquisition): markers left without a candidate compete only among themselves
  // for the candidates nobody took. A marker that moved faster than its neighbour-limited gate
  // allows (the lower lip when the jaw drops, next to a still upper lip) is found again, because
  // the neighbour already holds its own blob and is out of the contest.
  std::vector<int> rows, cols;
  std::vector<char> taken(m, 0);
  for (int i = 0; i < n; ++i)
    if (result[i] >= 0) taken[result[i]] = 1;
    else rows.push_back(i);
  for (int j = 0; j < m; ++j)
    if (!taken[j]) cols.push_back(j);
  if (rows.empty() || cols.empty()) return result;
  Eigen::MatrixXd sub(rows.size(), cols.size());
  for (size_t a = 0; a < rows.size(); ++a)
    for (size_t b = 0; b < cols.size(); ++b) sub(a, b) = cost(rows[a], cols[b]);
  const std::vector<int> second = SolveGatedAssignment(sub, gates_among(rows, true));
  for (size_t a = 0; a < rows.size(); ++a)
    if (second[a] >= 0) result[rows[a]] = cols[second[a]];
  return result;
}

bool MarkerTracker::TryAutoInitialise(const std::vector<MarkerCandidate>& left,
                                      const std::vector<MarkerCandidate>& right,
                                      std::vector<int>* left_of_marker, std::vector<int>* right_of_marker) {
  const int n = layout_.size();
  if (static_cast<int>(left.size()) < n || static_cast<int>(right.size()) < n) return false;
  std::vector<Eigen::Vector2d> lp, rp;
  for (const auto& c : left) lp.push_back(c.centre_px);
  for (const auto& c : right) rp.push_back(c.centre_px);
  const auto pairs = MatchStereoCandidates(rig_, lp, rp, options_.stereo);
  if (static_cast<int>(pairs.size()) != n) return false;  // "the expected count in both views"
  std::vector<Eigen::Vector3d> points;
  for (const auto& [i, j] : pairs) {
    const auto p = TriangulateStereo(rig_, lp[i], rp[j], options_.triangulation);
    if (!p) return false;
    points.push_back(p->point_in_left_mm);
  }
  const auto fit = FitLayoutToPoints(layout_, points, options_.layout_fit);
  if (!fit) return false;
  left_of_marker->assign(n, -1);
  right_of_marker->assign(n, -1);
  for (int k = 0; k < n; ++k) {
    (*left_of_marker)[k] = pairs[fit->point_of_marker[k]].first;
    (*right_of_marker)[k] = pairs[fit->point_of_marker[k]].second;
  }
  return true;
}

TrackedFrame MarkerTracker::Process(const cv::Mat& left, const cv::Mat& right, int64_t index,
                                    double time_s) {
  for (const auto* img : {&left, &right}) {
    const CameraIntrinsics& cam = img == &left ? rig_.left : rig_.right;
    const char* which = img == &left ? "left" : "right";
    if (img->empty() || img->type() != CV_8UC3)
      throw Error(std::string("tracker: frame ") + std::to_string(index) + ": the " + which +
                  " image is empty or not 8-bit BGR");
    if (img->cols != cam.width_px || img->rows != cam.height_px)
      throw Error(std::string("tracker: frame ") + std::to_string(index) + ": the " + which + " image is " +
                  std::to_string(img->cols) + "x" + std::to_string(img->rows) + " but the rig's " + which +
                  " camera is " + std::to_string(cam.width_px) + "x" + std::to_string(cam.height_px));
  }
  const int n = layout_.size();
  std::vector<int> lom(n, -1), rom(n, -1);
  std::vector<MarkerCandidate> lc, rc;
  if (!initialised_) {
    lc = detector_.Detect(left, predicate_);
    rc = detector_.Detect(right, predicate_);
    if (options_.auto_initialise && TryAutoInitialise(lc, rc, &lom, &rom)) {
      initialised_ = true;
      stats_.assign(n, MarkerStats{});
      for (State& s : state_) {
        s = State{};
        s.known = true;
        s.filter = PointFilter(options_.filter);
      }
    }
  } else {
    // Predicted positions: last detections, or projections of the head-carried 3D position.
    std::vector<Eigen::Vector2d> pl(n), pr(n);
    std::vector<cv::Rect> wl, wr;
    for (int i = 0; i < n; ++i) {
      pl[i] = state_[i].pred_left;
      pr[i] = state_[i].pred_right;
      // A marker not tracked last frame may have moved far from where it was carried: wider window.
      const double r = state_[i].status == MarkerStatus::kTracked ? options_.search_radius_px
                                                                  : options_.reacquire_radius_px;
      const int ri = static_cast<int>(std::ceil(r));
      wl.emplace_back(static_cast<int>(std::lround(pl[i].x())) - ri, static_cast<int>(std::lround(pl[i].y())) - ri,
                      2 * ri + 1, 2 * ri + 1);
      wr.emplace_back(static_cast<int>(std::lround(pr[i].x())) - ri, static_cast<int>(std::lround(pr[i].y())) - ri,
                      2 * ri + 1, 2 * ri + 1);
    }
    if (options_.region_search) {
      lc = detector_.DetectInRegions(left, predicate_, wl);
      rc = detector_.DetectInRegions(right, predicate_, wr);
    } else {
      lc = detector_.Detect(left, predicate_);
      rc = detector_.Detect(right, predicate_);
    }
    lom = AssignView(pl, lc);
    rom = AssignView(pr, rc);
  }
  last_left_ = lc;
  last_right_ = rc;
  return Finish(index, time_s, lom, rom, std::move(lc), std::move(rc));
}

TrackedFrame MarkerTracker::Finish(int64_t index, double time_s, const std::vector<int>& lom,
                                   const std::vector<int>& rom, std::vector<MarkerCandidate> lc,
                                   std::vector<MarkerCandidate> rc) {
  const int n = layout_.size();
  last_time_s_ = time_s;
  TrackedFrame out;
  out.index = index;
  out.time_s = time_s;
  out.markers.assign(n, TrackedMarker{});
  out.template_initialised = initialised_;
  if (!initialised_) {
    out.left_candidates = std::move(lc);
    out.right_candidates = std::move(rc);
    out.neutral_ready = neutral_.ready();
    return out;
  }
  // Epipolar check and triangulation of markers seen in both views.
  std::vector<std::optional<Eigen::Vector3d>> tracked(n);
  for (int i = 0; i < n; ++i) {
    TrackedMarker& m = out.markers[i];
    m.seen_left = lom[i] >= 0;
    m.seen_right = rom[i] >= 0;
    if (m.seen_left) m.left_px = lc[lom[i]].centre_px;
    if (m.seen_right) m.right_px = rc[rom[i]].centre_px;
    if (!(m.seen_left && m.seen_right)) continue;
    m.epipolar_distance_px = EpipolarDistancePx(rig_, *m.left_px, *m.right_px);
    if (m.epipolar_distance_px > options_.stereo.max_epipolar_px) {
      // One of the two views took a wrong blob: trust neither this frame.
      m.seen_left = m.seen_right = false;
      m.left_px.reset();
      m.right_px.reset();
      continue;
    }
    const auto p = TriangulateStereo(rig_, *m.left_px, *m.right_px, options_.triangulation);
    if (!p) continue;
    m.raw_point_in_left_mm = p->point_in_left_mm;
    m.reprojection_error_px = p->reprojection_error_px;
    m.status = MarkerStatus::kTracked;
    m.point_in_left_mm = state_[i].filter.Update(p->point_in_left_mm, time_s);
    tracked[i] = m.point_in_left_mm;
  }
  // Head pose from the tracked anchors.
  std::vector<std::optional<Eigen::Vector3d>> anchors_now;
  for (int a : anchors_) anchors_now.push_back(tracked[a]);
  std::optional<HeadPose> pose;
  if (neutral_.ready() || options_.head.method == HeadFrameMethod::kPaperAnchors) {
    const std::vector<Eigen::Vector3d> neutral_anchors =
        neutral_.ready() ? neutral_.AnchorsInHead() : std::vector<Eigen::Vector3d>{};
    HeadPoseOptions ho = options_.head;
    pose = EstimateHeadPose(anchors_now, neutral_anchors,
                            paper_order_in_anchors_ ? &*paper_order_in_anchors_ : nullptr,
                            anchor_names_, ho, last_camera_from_head_);
  } else if (paper_order_in_anchors_) {
    // Before the neutral reference exists, the paper's construction gives a provisional frame.
    HeadPoseOptions ho = options_.head;
    ho.method = HeadFrameMethod::kPaperAnchors;
    pose = EstimateHeadPose(anchors_now, {}, &*paper_order_in_anchors_, anchor_names_, ho);
  }
  if (pose) {
    out.camera_from_head = pose->camera_from_head;
    for (const std::string& w : pose->warnings) out.warnings.push_back(w);
    last_camera_from_head_ = pose->camera_from_head;
  }
  const std::optional<Rigid3d> camera_from_head =
      out.camera_from_head ? out.camera_from_head : last_camera_from_head_;

  int lost_count = 0;
  for (int i = 0; i < n; ++i) {
    State& s = state_[i];
    TrackedMarker& m = out.markers[i];
    if (m.status == MarkerStatus::kTracked) {
      s.carried_run = 0;
      s.last_in_camera = m.point_in_left_mm;
      if (out.camera_from_head) s.last_in_head = out.camera_from_head->Inverse() * *m.point_in_left_mm;
    } else {
      s.filter.Reset();
      ++s.carried_run;
      // Carry the last position along with the head when its pose is known (paper: "the previous
      // marker position is carried through"; here in the head frame, so head motion is followed).
      std::optional<Eigen::Vector3d> carried;
      if (s.last_in_head && camera_from_head) carried = *camera_from_head * *s.last_in_head;
      else if (s.last_in_camera) carried = s.last_in_camera;
      if (carried && s.carried_run <= options_.max_carried_frames) {
        m.status = MarkerStatus::kCarried;
        m.point_in_left_mm = carried;
      } else {
        m.status = MarkerStatus::kLost;
      }
      // Predicted 2D where not seen: the projection of the carried position.
      if (carried) {
        if (!m.seen_left) m.left_px = rig_.left.Project(*carried);
        if (!m.seen_right) m.right_px = rig_.right.Project(rig_.right_from_left * *carried);
      }
      if (!m.left_px) m.left_px = s.pred_left;
      if (!m.right_px) m.right_px = s.pred_right;
    }
    // Search centre for the next frame: a marker seen in this frame and the last one moves on at
    // its image velocity (constant-velocity prediction; only the search centre, never a position).
    auto predict = [](bool seen, const Eigen::Vector2d& px, std::optional<Eigen::Vector2d>* last_seen) {
      Eigen::Vector2d next = px;
      if (seen && *last_seen) next = px + (px - **last_seen);
      *last_seen = seen ? std::optional<Eigen::Vector2d>(px) : std::nullopt;
      return next;
    };
    const bool seen_l = m.status == MarkerStatus::kTracked, seen_r = seen_l;
    s.pred_left = predict(seen_l, *m.left_px, &s.last_seen_left);
    s.pred_right = predict(seen_r, *m.right_px, &s.last_seen_right);
    s.status = m.status;
    if (m.point_in_left_mm && camera_from_head) m.point_in_head_mm = camera_from_head->Inverse() * *m.point_in_left_mm;
    MarkerStats& st = stats_[i];
    if (m.status == MarkerStatus::kTracked) ++st.tracked;
    else if (m.status == MarkerStatus::kCarried) ++st.carried;
    else ++st.lost, ++lost_count;
  }
  // Neutral reference, then divergences (paper, sec. 4).
  if (!neutral_.ready()) neutral_.Add(tracked);
  if (neutral_.ready()) {
    for (int i = 0; i < n; ++i) {
      TrackedMarker& m = out.markers[i];
      const Eigen::Vector3d& rest = neutral_.neutral_in_head()[i];
      if (m.point_in_head_mm && rest.allFinite()) m.divergence_mm = *m.point_in_head_mm - rest;
    }
  }
  out.neutral_ready = neutral_.ready();
  all_lost_run_ = lost_count == n ? all_lost_run_ + 1 : 0;
  if (all_lost_run_ >= options_.reinitialise_after_lost_frames) {
    out.warnings.push_back("every marker lost for " + std::to_string(all_lost_run_) +
                           " frames: template reset, searching the whole image");
    ResetTemplate();
  }
  out.left_candidates = std::move(lc);
  out.right_candidates = std::move(rc);
  return out;
}

std::optional<std::string> MarkerTracker::InitialiseFromClicks(const std::vector<Eigen::Vector2d>& left_clicks,
                                                               const std::vector<Eigen::Vector2d>& right_clicks,
                                                               double snap_radius_px) {
  const int n = layout_.size();
  if (static_cast<int>(left_clicks.size()) != n)
    return "expected " + std::to_string(n) + " left clicks (one per layout marker), got " +
           std::to_string(left_clicks.size());
  if (!right_clicks.empty() && static_cast<int>(right_clicks.size()) != n)
    return "expected " + std::to_string(n) + " right clicks or none, got " + std::to_string(right_clicks.size());
  auto snap = [&](const std::vector<MarkerCandidate>& cands, const Eigen::Vector2d& click,
                  std::vector<char>& used) -> int {
    int best = -1;
    double best_d = snap_radius_px;
    for (size_t j = 0; j < cands.size(); ++j) {
      const double d = (cands[j].centre_px - click).norm();
      if (!used[j] && d <= best_d) best_d = d, best = static_cast<int>(j);
    }
    if (best >= 0) used[best] = true;
    return best;
  };
  std::vector<char> used_l(last_left_.size(), false), used_r(last_right_.size(), false);
  std::vector<int> lom(n, -1), rom(n, -1);
  for (int i = 0; i < n; ++i) {
    lom[i] = snap(last_left_, left_clicks[i], used_l);
    if (lom[i] < 0) return "no candidate within " + std::to_string(snap_radius_px) + " px of the click for '" +
                           layout_.markers[i].name + "' in the left view";
  }
  if (!right_clicks.empty()) {
    for (int i = 0; i < n; ++i) {
      rom[i] = snap(last_right_, right_clicks[i], used_r);
      if (rom[i] < 0) return "no candidate within " + std::to_string(snap_radius_px) + " px of the click for '" +
                             layout_.markers[i].name + "' in the right view";
    }
  } else {
    std::vector<Eigen::Vector2d> lp, rp;
    for (int i = 0; i < n; ++i) lp.push_back(last_left_[lom[i]].centre_px);
    for (const auto& c : last_right_) rp.push_back(c.centre_px);
    for (const auto& [i, j] : MatchStereoCandidates(rig_, lp, rp, options_.stereo)) rom[i] = j;
    for (int i = 0; i < n; ++i)
      if (rom[i] < 0) return "no right-view candidate on the epipolar line of '" + layout_.markers[i].name + "'";
  }
  for (int i = 0; i < n; ++i)
    if (EpipolarDistancePx(rig_, last_left_[lom[i]].centre_px, last_right_[rom[i]].centre_px) >
        options_.stereo.max_epipolar_px)
      return "the clicks for '" + layout_.markers[i].name + "' violate the epipolar constraint";
  ResetTemplate();
  initialised_ = true;
  for (int i = 0; i < n; ++i) {
    State& s = state_[i];
    s.known = true;
    s.pred_left = last_left_[lom[i]].centre_px;
    s.pred_right = last_right_[rom[i]].centre_px;
    s.status = MarkerStatus::kTracked;
    if (auto p = TriangulateStereo(rig_, s.pred_left, s.pred_right, options_.triangulation))
      s.last_in_camera = p->point_in_left_mm;
  }
  return std::nullopt;
}

}  // namespace facecap
