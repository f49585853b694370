#include "facecap/tracking/marker_tracker.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <nlohmann/json.hpp>

#include "facecap/core/error.h"
#include "facecap/tracking/assignment.h"

namespace facecap {

namespace {

// The candidates' stereo pairs (epipolar matching) and their triangulated points in the left
// camera frame; false when a pair does not triangulate.
bool TriangulatedPairs(const StereoRig& rig, const TrackerOptions& options, const std::vector<MarkerCandidate>& left,
                       const std::vector<MarkerCandidate>& right, std::vector<std::pair<int, int>>* pairs,
                       std::vector<Eigen::Vector3d>* points_in_left_mm) {
  std::vector<Eigen::Vector2d> lp, rp;
  for (const auto& c : left) lp.push_back(c.centre_px);
  for (const auto& c : right) rp.push_back(c.centre_px);
  *pairs = MatchStereoCandidates(rig, lp, rp, options.stereo);
  points_in_left_mm->clear();
  for (const auto& [i, j] : *pairs) {
    const auto p = TriangulateStereo(rig, lp[i], rp[j], options.triangulation);
    if (!p) return false;
    points_in_left_mm->push_back(p->point_in_left_mm);
  }
  return true;
}

// The viewing ray of a pixel of view 0 (left) or 1 (right), in the left camera frame (mm).
struct ViewRay {
  Eigen::Vector3d origin_mm, direction;  // unit direction
  Eigen::Vector3d At(double depth_mm) const { return origin_mm + depth_mm * direction; }
  double DepthNearest(const Eigen::Vector3d& p_mm) const { return direction.dot(p_mm - origin_mm); }
};

ViewRay RayOfPixel(const StereoRig& rig, int view, const Eigen::Vector2d& pixel) {
  const Eigen::Vector2d u = (view == 0 ? rig.left : rig.right).UndistortToNormalised(pixel);
  const Eigen::Vector3d in_camera = Eigen::Vector3d(u.x(), u.y(), 1.0).normalized();
  if (view == 0) return {Eigen::Vector3d::Zero(), in_camera};
  const Eigen::Matrix3d& R = rig.right_from_left.R;
  return {-(R.transpose() * rig.right_from_left.t_mm), R.transpose() * in_camera};
}

// A point of the left camera frame (mm) in view 0 (left) or 1 (right); none behind the camera.
std::optional<Eigen::Vector2d> ProjectInView(const StereoRig& rig, int view, const Eigen::Vector3d& p_in_left_mm) {
  return view == 0 ? rig.left.Project(p_in_left_mm) : rig.right.Project(rig.right_from_left * p_in_left_mm);
}

// Each layout marker's left and right candidate from a fit of the layout to the pairs' points.
void LabelsFromFit(const LayoutFit& fit, const std::vector<std::pair<int, int>>& pairs, int markers,
                   std::vector<int>* left_of_marker, std::vector<int>* right_of_marker) {
  left_of_marker->assign(markers, -1);
  right_of_marker->assign(markers, -1);
  for (int k = 0; k < markers; ++k) {
    if (fit.point_of_marker[k] < 0) continue;
    (*left_of_marker)[k] = pairs[fit.point_of_marker[k]].first;
    (*right_of_marker)[k] = pairs[fit.point_of_marker[k]].second;
  }
}

}  // namespace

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
  cut.Check();
  if (cut_recheck_frames < 1) throw Error("tracker: cut_recheck_frames must be >= 1");
  layout_fit.Check();
  filter.Check();
  head.Check();
  colour_adaptation.Check();
  faint.Check();
  epipolar.Check();
  if (!(faint_gate_mm > 0)) throw Error("tracker: faint_gate_mm must be positive");
  if (!(epipolar_gate_mm > 0)) throw Error("tracker: epipolar_gate_mm must be positive");
  if (!(single_view_gate_mm > 0)) throw Error("tracker: single_view_gate_mm must be positive");
  if (single_view_max_frames < 1) throw Error("tracker: single_view_max_frames must be >= 1");
  if (!(faint_min_elongation >= 1)) throw Error("tracker: faint_min_elongation must be >= 1");
  if (!(search_radius_px >= 4)) throw Error("tracker: search_radius_px must be >= 4");
  if (!(reacquire_radius_px >= search_radius_px))
    throw Error("tracker: reacquire_radius_px must be >= search_radius_px");
  if (!(max_jump_px > 0)) throw Error("tracker: max_jump_px must be positive");
  if (!(neighbour_gate_fraction > 0 && neighbour_gate_fraction <= 0.5))
    throw Error("tracker: neighbour_gate_fraction must be in (0, 0.5] so two markers never share a gate");
  if (max_carried_frames < 0) throw Error("tracker: max_carried_frames must be >= 0");
  if (neutral_frames < 1) throw Error("tracker: neutral_frames must be >= 1");
  if (reinitialise_after_lost_frames < 1) throw Error("tracker: reinitialise_after_lost_frames must be >= 1");
  if (!(label_gate_mm > 0)) throw Error("tracker: label_gate_mm must be positive");
  if (!(reacquire_gate_mm >= label_gate_mm)) throw Error("tracker: reacquire_gate_mm must be >= label_gate_mm");
  if (!(max_divergence_mm > 0)) throw Error("tracker: max_divergence_mm must be positive");
  if (!(min_area_ratio >= 0 && min_area_ratio < 1)) throw Error("tracker: min_area_ratio must be in [0, 1)");
  if (refit_after_frames < 1) throw Error("tracker: refit_after_frames must be >= 1");
  if (init_max_missing < 0) throw Error("tracker: init_max_missing must be >= 0");
  if (body_refit_min_markers < 4) throw Error("tracker: body_refit_min_markers must be >= 4");
  if (!(body_refit_max_rms_mm > 0)) throw Error("tracker: body_refit_max_rms_mm must be positive");
  if (!(separability_warning >= 0 && separability_warning < 1))
    throw Error("tracker: separability_warning must be in [0, 1)");
}

TrackerOptions TrackerOptions::Paper() {
  TrackerOptions o;
  o.filter.kind = FilterKind::kMean3;
  o.filter_in_head_frame = false;
  o.relabel_3d = false;
  o.colour_adaptation.enabled = false;
  o.faint_search = false;
  o.single_view = false;
  o.cut_centre = false;
  o.detection.shaded_background = false;
  return o;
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
  j["shaded_background"] = detection.shaded_background;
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
  j["filter_in_head_frame"] = filter_in_head_frame;
  j["relabel_3d"] = relabel_3d;
  j["label_gate_mm"] = label_gate_mm;
  j["reacquire_gate_mm"] = reacquire_gate_mm;
  j["max_divergence_mm"] = max_divergence_mm;
  j["min_area_ratio"] = min_area_ratio;
  j["refit_after_frames"] = refit_after_frames;
  j["init_max_missing"] = init_max_missing;
  j["body_refit_min_markers"] = body_refit_min_markers;
  j["body_refit_max_rms_mm"] = body_refit_max_rms_mm;
  j["separability_warning"] = separability_warning;
  j["colour_adaptation"] = colour_adaptation.ToJson();
  j["faint_search"] = faint_search;
  j["faint_gate_mm"] = faint_gate_mm;
  j["epipolar_search"] = epipolar_search;
  j["epipolar_gate_mm"] = epipolar_gate_mm;
  j["cut_centre"] = cut_centre;
  j["cut_recheck_frames"] = cut_recheck_frames;
  j["single_view"] = single_view;
  j["single_view_gate_mm"] = single_view_gate_mm;
  j["single_view_max_frames"] = single_view_max_frames;
  j["faint_min_elongation"] = faint_min_elongation;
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
    o.detection.shaded_background = j.value("shaded_background", o.detection.shaded_background);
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
    o.filter_in_head_frame = j.value("filter_in_head_frame", o.filter_in_head_frame);
    o.relabel_3d = j.value("relabel_3d", o.relabel_3d);
    o.label_gate_mm = j.value("label_gate_mm", o.label_gate_mm);
    o.reacquire_gate_mm = j.value("reacquire_gate_mm", o.reacquire_gate_mm);
    o.max_divergence_mm = j.value("max_divergence_mm", o.max_divergence_mm);
    o.min_area_ratio = j.value("min_area_ratio", o.min_area_ratio);
    o.refit_after_frames = j.value("refit_after_frames", o.refit_after_frames);
    o.init_max_missing = j.value("init_max_missing", o.init_max_missing);
    o.body_refit_min_markers = j.value("body_refit_min_markers", o.body_refit_min_markers);
    o.body_refit_max_rms_mm = j.value("body_refit_max_rms_mm", o.body_refit_max_rms_mm);
    o.separability_warning = j.value("separability_warning", o.separability_warning);
    o.faint_search = j.value("faint_search", o.faint_search);
    o.faint_gate_mm = j.value("faint_gate_mm", o.faint_gate_mm);
    o.epipolar_search = j.value("epipolar_search", o.epipolar_search);
    o.epipolar_gate_mm = j.value("epipolar_gate_mm", o.epipolar_gate_mm);
    o.cut_centre = j.value("cut_centre", o.cut_centre);
    o.cut_recheck_frames = j.value("cut_recheck_frames", o.cut_recheck_frames);
    o.single_view = j.value("single_view", o.single_view);
    o.single_view_gate_mm = j.value("single_view_gate_mm", o.single_view_gate_mm);
    o.single_view_max_frames = j.value("single_view_max_frames", o.single_view_max_frames);
    o.faint_min_elongation = j.value("faint_min_elongation", o.faint_min_elongation);
    if (j.contains("colour_adaptation"))
      o.colour_adaptation = ColourAdaptationOptions::FromJson(j["colour_adaptation"], source + ": colour_adaptation");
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

MarkerTracker::MarkerTracker(StereoRig rig, MarkerLayout layout, ColourPredicate predicate, TrackerOptions options)
    : rig_(std::move(rig)),
      layout_(std::move(layout)),
      predicate_(std::move(predicate)),
      detect_predicate_(predicate_),
      options_(options),
      adaptation_(std::max(0, layout_.size()), options.colour_adaptation),
      detector_(options.detection),
      neutral_(std::max(3, layout_.size()),
               layout_.AnchorIndices().size() >= 3 ? layout_.AnchorIndices() : std::vector<int>{0, 1, 2}, std::nullopt,
               options.neutral_frames) {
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
  detect_predicate_ = predicate_;
  adaptation_ = ColourAdaptation(layout_.size(), options_.colour_adaptation);
  score_baseline_ = 0;
  score_frames_ = 0;
  separability_warned_ = false;
}

void MarkerTracker::set_filter(const FilterSettings& filter) {
  filter.Check();
  options_.filter = filter;
  for (State& s : state_) s.filter = PointFilter(options_.filter);
  pose_filter_ = PoseFilter(options_.filter);
}

void MarkerTracker::ResetTemplate() {
  initialised_ = false;
  all_lost_run_ = 0;
  state_.assign(layout_.size(), State{});
  for (State& s : state_) s.filter = PointFilter(options_.filter);
  stats_.assign(layout_.size(), MarkerStats{});
  last_camera_from_head_.reset();
  camera_from_ref_.reset();
  prev_camera_from_ref_.reset();
  ref_from_head_.reset();
  broken_run_ = unsupported_run_ = nothing_run_ = 0;
  refit_pending_ = false;
  init_fit_.reset();
  prior_model_in_ref_.clear();
  prior_template_in_ref_.clear();
  pose_filter_ = PoseFilter(options_.filter);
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
    if (result[i] >= 0)
      taken[result[i]] = 1;
    else
      rows.push_back(i);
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
                                      const std::vector<MarkerCandidate>& right, std::vector<int>* left_of_marker,
                                      std::vector<int>* right_of_marker) {
  const int n = layout_.size();
  // With the body model, a few markers may be missing (hidden, turned away): their place comes
  // from the layout fit until they are seen.
  const int min_pairs = options_.relabel_3d ? std::max(4, n - options_.init_max_missing) : n;
  if (static_cast<int>(left.size()) < min_pairs || static_cast<int>(right.size()) < min_pairs) return false;
  std::vector<std::pair<int, int>> pairs;
  std::vector<Eigen::Vector3d> points;
  if (!TriangulatedPairs(rig_, options_, left, right, &pairs, &points)) return false;
  const int np = static_cast<int>(pairs.size());
  if (np < min_pairs || np > n) return false;  // "the expected count in both views"
  const auto fit = np == n ? FitLayoutToPoints(layout_, points, options_.layout_fit)
                           : FitLayoutToSomePoints(layout_, points, options_.layout_fit);
  if (!fit) return false;
  LabelsFromFit(*fit, pairs, n, left_of_marker, right_of_marker);
  init_fit_ = fit;
  return true;
}

bool MarkerTracker::TryFitBodyModel(const std::vector<MarkerCandidate>& left, const std::vector<MarkerCandidate>& right,
                                    std::vector<int>* left_of_marker, std::vector<int>* right_of_marker) {
  const int n = layout_.size();
  if (!camera_from_ref_) return false;
  // The body model as a layout: the markers' body-frame positions (the camera frame at the
  // initialisation, when the subject faced the cameras) in the layout's axes (+Y up, +Z out of
  // the face), about their centre.
  MarkerLayout body = layout_;
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  for (const State& s : state_) {
    if (!s.model_in_ref) return false;
    centre += *s.model_in_ref;
  }
  centre /= n;
  const Eigen::Matrix3d layout_from_camera = Eigen::Vector3d(1, -1, -1).asDiagonal();
  for (int i = 0; i < n; ++i) body.markers[i].position_mm = layout_from_camera * (*state_[i].model_in_ref - centre);
  std::vector<std::pair<int, int>> pairs;
  std::vector<Eigen::Vector3d> points;
  if (!TriangulatedPairs(rig_, options_, left, right, &pairs, &points)) return false;
  const int np = static_cast<int>(pairs.size());
  if (np < options_.body_refit_min_markers || np > n) return false;
  // The subject's own shape: rigid up to the expressions (scale within 5 %, RMS a few mm).
  LayoutFitOptions fit_options = options_.layout_fit;
  fit_options.max_rms_mm = options_.body_refit_max_rms_mm;
  fit_options.min_scale = 0.95;
  fit_options.max_scale = 1.05;
  const auto fit = FitLayoutToSomePoints(body, points, fit_options);
  if (!fit) return false;
  LabelsFromFit(*fit, pairs, n, left_of_marker, right_of_marker);
  // camera_from_ref = camera_from_layout x layout_from_ref (the scale left out: a rigid body).
  Rigid3d pose;
  pose.R = fit->R * layout_from_camera;
  pose.t_mm = fit->t_mm - pose.R * centre;
  camera_from_ref_ = pose;
  prev_camera_from_ref_.reset();
  unsupported_run_ = 0;
  broken_run_ = 0;
  for (State& s : state_) s.model_velocity.setZero();
  return true;
}

TrackedFrame MarkerTracker::Process(const cv::Mat& left, const cv::Mat& right, int64_t index, double time_s) {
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
  pair_memo_.Clear();  // this frame's pairs only (stereo_pair_memo.h: the same results, computed once)
  const int n = layout_.size();
  std::vector<int> lom(n, -1), rom(n, -1);
  std::vector<MarkerCandidate> lc, rc;
  std::vector<std::string> warnings;
  bool refitted = false, full_image_searched = false;
  if (initialised_ && refit_pending_) {
    // The body fit broke: fit the layout to the whole image again (template initialisation),
    // keeping the neutral reference and the stats.
    refit_pending_ = false;
    lc = detector_.Detect(left, detect_predicate_);
    rc = detector_.Detect(right, detect_predicate_);
    full_image_searched = true;
    if (TryAutoInitialise(lc, rc, &lom, &rom)) {
      refitted = true;
      warnings.push_back("the markers no longer fitted the head: the layout was fitted again");
      // The body model learned so far (the subject's own placement, closer than the layout)
      // places the markers this refit does not see (AssignInThreeD's first frame).
      prior_model_in_ref_.assign(n, std::nullopt);
      prior_template_in_ref_.assign(n, std::nullopt);
      for (int i = 0; i < n; ++i) {
        prior_model_in_ref_[i] = state_[i].model_in_ref;
        prior_template_in_ref_[i] = state_[i].template_in_ref;
      }
      for (State& s : state_) {
        s.model_in_ref.reset();
        s.template_in_ref.reset();
        s.model_velocity.setZero();
        s.area_left_px = s.area_right_px = 0;
      }
      camera_from_ref_.reset();
      prev_camera_from_ref_.reset();
      broken_run_ = 0;
    } else if (options_.relabel_3d && TryFitBodyModel(lc, rc, &lom, &rom)) {
      refitted = true;
      warnings.push_back("the markers were found again by the body model");
    }
  }
  if (!initialised_) {
    lc = detector_.Detect(left, detect_predicate_);
    rc = detector_.Detect(right, detect_predicate_);
    if (options_.auto_initialise && TryAutoInitialise(lc, rc, &lom, &rom)) {
      initialised_ = true;
      stats_.assign(n, MarkerStats{});
      for (State& s : state_) {
        s = State{};
        s.known = true;
        s.filter = PointFilter(options_.filter);
      }
      pose_filter_ = PoseFilter(options_.filter);
    }
  } else if (!refitted) {
    // Search centres: with the body model, the predicted 3D position (body pose moved on at its
    // velocity x the marker's body-frame position moved on at its own) projected into both views;
    // else the last detections, or projections of the carried 3D position.
    const std::optional<Rigid3d> body = options_.relabel_3d ? PredictedBodyPose(time_s) : std::nullopt;
    std::vector<Eigen::Vector2d> pl(n), pr(n);
    std::vector<cv::Rect> wl, wr;
    for (int i = 0; i < n; ++i) {
      State& s = state_[i];
      pl[i] = s.pred_left;
      pr[i] = s.pred_right;
      s.predicted_in_camera.reset();
      if (body && s.model_in_ref) {
        const Eigen::Vector3d x = *body * (*s.model_in_ref + s.model_velocity);
        const auto ql = rig_.left.Project(x), qr = rig_.right.Project(rig_.right_from_left * x);
        if (ql && qr) {
          s.predicted_in_camera = x;
          pl[i] = *ql;
          pr[i] = *qr;
        }
      }
      // A marker not tracked last frame may have moved far from where it was carried: wider window.
      const double r = s.status == MarkerStatus::kTracked ? options_.search_radius_px : options_.reacquire_radius_px;
      const int ri = static_cast<int>(std::ceil(r));
      wl.emplace_back(static_cast<int>(std::lround(pl[i].x())) - ri, static_cast<int>(std::lround(pl[i].y())) - ri,
                      2 * ri + 1, 2 * ri + 1);
      wr.emplace_back(static_cast<int>(std::lround(pr[i].x())) - ri, static_cast<int>(std::lround(pr[i].y())) - ri,
                      2 * ri + 1, 2 * ri + 1);
    }
    if (full_image_searched) {
      // The refit found no layout: the whole image's candidates go to the usual assignment.
    } else if (options_.region_search) {
      lc = detector_.DetectInRegions(left, detect_predicate_, wl);
      rc = detector_.DetectInRegions(right, detect_predicate_, wr);
    } else {
      lc = detector_.Detect(left, detect_predicate_);
      rc = detector_.Detect(right, detect_predicate_);
    }
    if (options_.relabel_3d && options_.region_search && !full_image_searched) {
      // A window found fewer blobs than markers tracked last frame (one moved out of its window,
      // or is hidden): the whole image is searched too, its blobs added to the windows'.
      // (Markers last measured from a faint candidate in a view are not expected there: the
      // predicate did not see them, and the whole image would not either.)
      int expected_left = 0, expected_right = 0;
      for (const State& s : state_) {
        expected_left += s.status == MarkerStatus::kTracked && !s.faint_left;
        expected_right += s.status == MarkerStatus::kTracked && !s.faint_right;
      }
      auto add_whole_image = [&](const cv::Mat& img, std::vector<MarkerCandidate>* cands) {
        for (const MarkerCandidate& c : detector_.Detect(img, detect_predicate_)) {
          bool dup = false;
          for (const MarkerCandidate& d : *cands) dup |= (d.centre_px - c.centre_px).norm() < 2.0;
          if (!dup) cands->push_back(c);
        }
      };
      if (static_cast<int>(lc.size()) < expected_left) add_whole_image(left, &lc);
      if (static_cast<int>(rc.size()) < expected_right) add_whole_image(right, &rc);
    }
    lom = AssignView(pl, lc);
    rom = AssignView(pr, rc);
    if (options_.relabel_3d && options_.faint_search) AddFaintCandidates(left, right, pl, pr, lom, rom, &lc, &rc);
  }
  std::vector<char> relabelled(n, 0);
  single_view_point_.assign(n, std::nullopt);
  single_view_offset_px_.assign(n, -1.0);
  if (initialised_ && options_.relabel_3d) AssignInThreeD(&lom, &rom, lc, rc, time_s, &relabelled, &warnings);
  if (initialised_ && options_.relabel_3d && options_.cut_centre) CorrectCutBlobs(left, right, lom, rom, &lc, &rc);
  last_left_ = lc;
  last_right_ = rc;
  TrackedFrame out = Finish(index, time_s, lom, rom, std::move(lc), std::move(rc));
  for (int i = 0; i < n && i < static_cast<int>(out.markers.size()); ++i) out.markers[i].relabelled = relabelled[i];
  out.warnings.insert(out.warnings.begin(), warnings.begin(), warnings.end());
  return out;
}

void MarkerTracker::CorrectCutBlobs(const cv::Mat& left, const cv::Mat& right, const std::vector<int>& lom,
                                    const std::vector<int>& rom, std::vector<MarkerCandidate>* lc,
                                    std::vector<MarkerCandidate>* rc) {
  // Only the measurement moves: the labels are already assigned from the centroids.
  cut_wait_.resize(lom.size(), {0, 0});
  cut_refused_.resize(lom.size(), {0, 0});
  for (size_t i = 0; i < lom.size(); ++i)
    for (int view = 0; view < 2; ++view) {
      const int k = view == 0 ? lom[i] : rom[i];
      std::vector<MarkerCandidate>& cands = view == 0 ? *lc : *rc;
      if (k < 0 || k >= static_cast<int>(cands.size()) || cands[k].faint) continue;
      if (cut_wait_[i][view] > 0) {
        --cut_wait_[i][view];
        continue;
      }
      // The move across the cut only: along it the centroid is as good and the chords' midpoints,
      // fitted to a few short chords, add noise (docs/benchmarks.md, "Issue 11 (session 8)").
      if (const auto fit = FitCutBlob(view == 0 ? left : right, cands[k], options_.cut)) {
        cands[k].centre_px = fit->centre_across_cut_px;
        cut_refused_[i][view] = 0;
      } else {
        const int refused = cut_refused_[i][view];
        cut_refused_[i][view] = std::min(2, refused + 1);
        cut_wait_[i][view] = (options_.cut_recheck_frames << std::min(2, refused)) - 1;
      }
    }
}

void MarkerTracker::AddFaintCandidates(const cv::Mat& left, const cv::Mat& right,
                                       const std::vector<Eigen::Vector2d>& pl, const std::vector<Eigen::Vector2d>& pr,
                                       const std::vector<int>& lom, const std::vector<int>& rom,
                                       std::vector<MarkerCandidate>* lc, std::vector<MarkerCandidate>* rc) {
  // A marker predicted in 3D with a blob near its prediction in one view and none in the other:
  // turned edge-on to that camera, it may be there, too faint for the predicate.
  const size_t nl = lc->size(), nr = rc->size();
  auto nearest = [](const std::vector<MarkerCandidate>& cands, size_t count, const Eigen::Vector2d& px, double r) {
    int best = -1;
    for (size_t k = 0; k < count; ++k) {
      const double d2 = (cands[k].centre_px - px).squaredNorm();
      if (d2 <= r * r) r = std::sqrt(d2), best = static_cast<int>(k);
    }
    return best;
  };
  for (size_t i = 0; i < state_.size(); ++i) {
    const State& s = state_[i];
    if (!s.predicted_in_camera || s.status == MarkerStatus::kLost) continue;
    const double r = options_.faint.max_offset_px + 1;
    const int near_l = nearest(*lc, nl, pl[i], r), near_r = nearest(*rc, nr, pr[i], r);
    if ((near_l >= 0) == (near_r >= 0)) continue;
    // The view that misses it must have seen it edge-on before (an elongated blob) or faint.
    const bool left_missing = near_l < 0;
    const double elongation = left_missing ? s.elongation_left : s.elongation_right;
    const std::optional<Eigen::Vector3f>& colour = left_missing ? s.colour_left : s.colour_right;
    if (!colour || elongation < options_.faint_min_elongation) continue;
    const Eigen::Vector3d& g = adaptation_.baked_gain_bgr();
    const Eigen::Vector3f marker_bgr = colour->cwiseProduct((g.cwiseQuotient(s.colour_gain)).cast<float>());
    const cv::Mat& image = left_missing ? left : right;
    std::optional<MarkerCandidate> found =
        FindFaintMarker(image, left_missing ? pl[i] : pr[i], marker_bgr, options_.faint);
    if (!found && options_.epipolar_search && (left_missing ? lom[i] : rom[i]) < 0) {
      // Along the epipolar segment of the other view's whole blob (its label, else the blob near
      // the prediction), between the depths epipolar_gate_mm either side of the prediction's;
      // only when the view that misses it labelled no blob for it (else the pair exists).
      const int label = left_missing ? rom[i] : lom[i];
      const std::vector<MarkerCandidate>& seen = left_missing ? *rc : *lc;
      const int b = label >= 0 && !seen[label].faint ? label : (left_missing ? near_r : near_l);
      if (b >= 0 && !seen[b].faint) {
        const int missing_view = left_missing ? 0 : 1;
        const ViewRay ray = RayOfPixel(rig_, 1 - missing_view, seen[b].centre_px);
        const Eigen::Vector3d& x = *s.predicted_in_camera;
        const double t = ray.DepthNearest(x), gate = options_.epipolar_gate_mm;
        if ((ray.At(t) - x).norm() <= gate) {
          const auto from = ProjectInView(rig_, missing_view, ray.At(t - gate));
          const auto to = ProjectInView(rig_, missing_view, ray.At(t + gate));
          if (from && to) found = FindFaintMarkerOnEpipolar(image, *from, *to, marker_bgr, options_.epipolar);
        }
      }
    }
    if (!found) continue;
    std::vector<MarkerCandidate>* into = left_missing ? lc : rc;
    bool dup = false;
    for (size_t k = left_missing ? nl : nr; k < into->size(); ++k)
      dup |= ((*into)[k].centre_px - found->centre_px).norm() < 1.0;
    if (!dup) into->push_back(*found);
  }
}

std::optional<Rigid3d> MarkerTracker::PredictedBodyPose(double time_s) const {
  if (!camera_from_ref_) return std::nullopt;
  if (!prev_camera_from_ref_ || !(ref_time_s_ > prev_ref_time_s_)) return camera_from_ref_;
  // Constant velocity of the body in the camera frame: camera_from_ref(t) = delta^k camera_from_ref.
  const Rigid3d delta = *camera_from_ref_ * prev_camera_from_ref_->Inverse();
  const double k = std::clamp((time_s - ref_time_s_) / (ref_time_s_ - prev_ref_time_s_), 0.0, 3.0);
  const Eigen::AngleAxisd aa(delta.R);
  Rigid3d step;
  step.R = Eigen::AngleAxisd(k * aa.angle(), aa.axis()).toRotationMatrix();
  // Its translation: the markers' centre moves on at its velocity while the body turns about it.
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  int count = 0;
  for (const State& s : state_)
    if (s.model_in_ref) centre += *camera_from_ref_ * *s.model_in_ref, ++count;
  if (count) centre /= count;
  const Eigen::Vector3d centre_before = *prev_camera_from_ref_ * (camera_from_ref_->Inverse() * centre);
  step.t_mm = centre + k * (centre - centre_before) - step.R * centre;
  return step * *camera_from_ref_;
}

namespace {

// Robust rigid fit body -> camera: least squares, then twice refitted on the pairs within
// max(floor_mm, 3 x median residual). Returns the fit and the inlier flags.
std::optional<RigidFit> RobustRigid(const std::vector<Eigen::Vector3d>& body, const std::vector<Eigen::Vector3d>& cam,
                                    double floor_mm, std::vector<char>* inlier) {
  inlier->assign(body.size(), 1);
  std::optional<RigidFit> fit = FitRigid(body, cam);
  for (int round = 0; fit && round < 3; ++round) {
    std::vector<double> r = fit->residuals_mm;
    if (round > 0) {  // residuals of all pairs under the current fit
      r.clear();
      for (size_t k = 0; k < body.size(); ++k) r.push_back((cam[k] - fit->b_from_a * body[k]).norm());
    }
    std::vector<double> sorted = r;
    std::nth_element(sorted.begin(), sorted.begin() + sorted.size() / 2, sorted.end());
    const double limit = std::max(floor_mm, 3 * sorted[sorted.size() / 2]);
    std::vector<Eigen::Vector3d> a, b;
    for (size_t k = 0; k < body.size(); ++k) {
      (*inlier)[k] = r[k] <= limit;
      if ((*inlier)[k]) a.push_back(body[k]), b.push_back(cam[k]);
    }
    if (a.size() < 3) return std::nullopt;
    if (a.size() == body.size() && round > 0) break;
    fit = FitRigid(a, b);
  }
  return fit;
}

}  // namespace

void MarkerTracker::AssignInThreeD(std::vector<int>* lom, std::vector<int>* rom, const std::vector<MarkerCandidate>& lc,
                                   const std::vector<MarkerCandidate>& rc, double time_s, std::vector<char>* relabelled,
                                   std::vector<std::string>* warnings) {
  const int n = layout_.size();
  struct Cand {
    int l, r, origin;  // candidate indices; the marker whose per-view labels made it (-1: none)
    Eigen::Vector3d p;
  };
  std::vector<Cand> cands;
  std::vector<char> used_l(lc.size(), 0), used_r(rc.size(), 0);
  // How squarely marker i faces each camera under a body pose: |cos| between its normal, taken
  // radially from a head centre 70 mm behind the markers' centre (the body frame is a camera frame
  // of a frame the subject faced the cameras in), and its ray to that camera. A sticker's
  // projected area scales with it, so a head turn shrinks a blob that no hand cuts.
  Eigen::Vector3d head_centre_in_ref = Eigen::Vector3d::Zero();
  {
    int k = 0;
    for (const State& s : state_)
      if (s.model_in_ref) head_centre_in_ref += *s.model_in_ref, ++k;
    if (k) head_centre_in_ref = head_centre_in_ref / k + Eigen::Vector3d(0, 0, 70);
  }
  const Eigen::Vector3d right_centre_in_left = -(rig_.right_from_left.R.transpose() * rig_.right_from_left.t_mm);
  auto facing = [&](int i, const Rigid3d& camera_from_ref, const Eigen::Vector3d& camera_centre) {
    const State& s = state_[i];
    if (!s.model_in_ref) return 1.0;
    const Eigen::Vector3d normal = camera_from_ref.R * (*s.model_in_ref - head_centre_in_ref).normalized();
    const Eigen::Vector3d ray = (camera_centre - camera_from_ref * *s.model_in_ref).normalized();
    return std::max(0.1, std::abs(normal.dot(ray)));
  };
  // A blob much smaller than the marker's last one (that area scaled by how the turn since has
  // foreshortened it) is part-hidden. (A faint candidate's area is its sum of marker fractions:
  // blur keeps it, a hand cuts it.)
  auto part_hidden = [&](int i, int l, int r, const Rigid3d& camera_from_ref) {
    const State& s = state_[i];
    const double fl =
        s.facing_left > 0 ? std::min(1.0, facing(i, camera_from_ref, Eigen::Vector3d::Zero()) / s.facing_left) : 1.0;
    const double fr =
        s.facing_right > 0 ? std::min(1.0, facing(i, camera_from_ref, right_centre_in_left) / s.facing_right) : 1.0;
    return (l >= 0 && s.area_left_px > 0 && lc[l].area_px < options_.min_area_ratio * fl * s.area_left_px) ||
           (r >= 0 && s.area_right_px > 0 && rc[r].area_px < options_.min_area_ratio * fr * s.area_right_px);
  };
  auto faint = [&](int l, int r) { return (l >= 0 && lc[l].faint) || (r >= 0 && rc[r].faint); };
  auto on_epipolar = [&](int l, int r) { return (l >= 0 && lc[l].on_epipolar) || (r >= 0 && rc[r].on_epipolar); };
  for (int i = 0; i < n; ++i) {
    const int l = (*lom)[i], r = (*rom)[i];
    if (l < 0 || r < 0) continue;
    if (pair_memo_.EpipolarDistance(rig_, lc[l].centre_px, rc[r].centre_px) > options_.stereo.max_epipolar_px) continue;
    const auto& p = pair_memo_.Triangulate(rig_, lc[l].centre_px, rc[r].centre_px, options_.triangulation);
    if (!p) continue;
    used_l[l] = used_r[r] = 1;
    cands.push_back({l, r, i, p->point_in_left_mm});
  }
  // Every other epipolar pair of blobs no label took.
  {
    std::vector<int> fl, fr;
    std::vector<Eigen::Vector2d> pl, pr;
    for (size_t j = 0; j < lc.size(); ++j)
      if (!used_l[j]) fl.push_back(static_cast<int>(j)), pl.push_back(lc[j].centre_px);
    for (size_t j = 0; j < rc.size(); ++j)
      if (!used_r[j]) fr.push_back(static_cast<int>(j)), pr.push_back(rc[j].centre_px);
    if (!pl.empty() && !pr.empty())
      for (const auto& [a, b] : MatchStereoCandidates(rig_, pl, pr, options_.stereo)) {
        if (lc[fl[a]].faint && rc[fr[b]].faint) continue;  // one view at least sees it whole
        const auto& p = pair_memo_.Triangulate(rig_, pl[a], pr[b], options_.triangulation);
        if (p) cands.push_back({fl[a], fr[b], -1, p->point_in_left_mm});
      }
  }
  std::vector<Eigen::Vector3d> body_pred(n, Eigen::Vector3d::Zero());  // predicted body-frame positions
  std::vector<char> has_model(n, 0);
  for (int i = 0; i < n; ++i)
    if (state_[i].model_in_ref) body_pred[i] = *state_[i].model_in_ref + state_[i].model_velocity, has_model[i] = 1;

  // First frame (initialisation): the body frame is this camera frame; the labels are the layout fit's.
  if (!camera_from_ref_) {
    int count = 0;
    for (const Cand& c : cands)
      if (c.origin >= 0) {
        State& s = state_[c.origin];
        s.model_in_ref = s.template_in_ref = c.p;
        s.model_velocity.setZero();
        s.area_left_px = lc[c.l].area_px;
        s.area_right_px = rc[c.r].area_px;
        s.facing_left = s.facing_right = 0;  // not known until the body has a pose
        ++count;
      }
    // Markers a refit did not see: where the body model learned before puts them, moved by the
    // rigid fit of that model to the markers it did see (robust; >= 4 of them within 2.5 mm).
    if (!prior_model_in_ref_.empty()) {
      std::vector<Eigen::Vector3d> before, now;
      for (int i = 0; i < n; ++i)
        if (prior_model_in_ref_[i] && state_[i].model_in_ref)
          before.push_back(*prior_model_in_ref_[i]), now.push_back(*state_[i].model_in_ref);
      std::vector<char> ok;
      const auto fit = before.size() >= 4 ? RobustRigid(before, now, 2.5, &ok) : std::nullopt;
      if (fit && std::count(ok.begin(), ok.end(), 1) >= 4)
        for (int i = 0; i < n; ++i) {
          State& s = state_[i];
          if (!s.model_in_ref && prior_model_in_ref_[i]) s.model_in_ref = fit->b_from_a * *prior_model_in_ref_[i];
          if (!s.template_in_ref && prior_template_in_ref_[i])
            s.template_in_ref = fit->b_from_a * *prior_template_in_ref_[i];
        }
      prior_model_in_ref_.clear();
      prior_template_in_ref_.clear();
    }
    // Markers the initialisation did not see: where the layout fit puts them.
    if (init_fit_)
      for (int i = 0; i < n; ++i)
        if (!state_[i].model_in_ref)
          state_[i].model_in_ref = state_[i].template_in_ref =
              init_fit_->scale * (init_fit_->R * layout_.markers[i].position_mm) + init_fit_->t_mm;
    init_fit_.reset();
    if (count >= 3) {
      camera_from_ref_ = Rigid3d{};
      ref_time_s_ = time_s;
      prev_camera_from_ref_.reset();
    }
    return;
  }

  // Body pose: the robust fit of the per-view labels, or the predicted pose, whichever more labels fit.
  const std::optional<Rigid3d> predicted = PredictedBodyPose(time_s);
  std::vector<Eigen::Vector3d> fb, fc;
  for (const Cand& c : cands)
    if (c.origin >= 0 && has_model[c.origin]) fb.push_back(body_pred[c.origin]), fc.push_back(c.p);
  std::vector<char> inlier;
  const double inlier_mm = 4.0;
  const std::optional<RigidFit> fit = fb.size() >= 3 ? RobustRigid(fb, fc, 2.5, &inlier) : std::nullopt;
  auto count_fitting = [&](const Rigid3d& pose) {
    int k = 0;
    for (size_t j = 0; j < fb.size(); ++j) k += (fc[j] - pose * fb[j]).norm() <= inlier_mm;
    return k;
  };
  std::optional<Rigid3d> pose;
  int fitting = 0;
  if (fit) pose = fit->b_from_a, fitting = count_fitting(fit->b_from_a);
  if (predicted) {
    const int k = count_fitting(*predicted);
    if (!pose || k > fitting) pose = predicted, fitting = k;
  }
  if (!pose) return;
  broken_run_ = fb.size() >= 4 && fitting < 3 ? broken_run_ + 1 : 0;
  if (broken_run_ >= options_.refit_after_frames) {
    refit_pending_ = true;
    broken_run_ = 0;
    warnings->push_back("only " + std::to_string(fitting) + " of " + std::to_string(fb.size()) +
                        " markers fit the head: fitting the layout again");
  }

  // Two-pass gated assignment of the candidates to the predicted positions (as in the views).
  std::vector<Eigen::Vector3d> x(n);
  for (int i = 0; i < n; ++i) x[i] = *pose * body_pred[i];
  const int m = static_cast<int>(cands.size());
  const double inf = std::numeric_limits<double>::infinity();
  Eigen::MatrixXd cost = Eigen::MatrixXd::Constant(n, std::max(m, 1), inf);
  // The second pass (re-acquisition) measures from the nearer of the prediction and the marker's
  // place at initialisation under this pose: a last measurement of a sticker turning edge-on (its
  // depth many mm off) must not keep the marker from being found again where it belongs.
  Eigen::MatrixXd reacquire_cost = cost;
  const Rigid3d ref_from_camera = pose->Inverse();
  for (int i = 0; i < n; ++i) {
    if (!has_model[i]) continue;
    for (int c = 0; c < m; ++c) {
      const Eigen::Vector3d in_ref = ref_from_camera * cands[c].p;
      double from_template = inf;
      if (state_[i].template_in_ref) {
        from_template = (in_ref - *state_[i].template_in_ref).norm();
        if (from_template > options_.max_divergence_mm) continue;  // implausible for this marker's place on the face
      }
      const double d = (cands[c].p - x[i]).norm();
      if (faint(cands[c].l, cands[c].r) &&
          d > (on_epipolar(cands[c].l, cands[c].r) ? options_.epipolar_gate_mm : options_.faint_gate_mm))
        continue;
      cost(i, c) = d;
      reacquire_cost(i, c) = std::min(d, from_template);
    }
  }
  if (m == 0) cost.resize(n, 0), reacquire_cost.resize(n, 0);
  auto nearest_among = [&](int i, const std::vector<int>& rows) {
    double d = inf;
    for (int k : rows)
      if (k != i && has_model[k]) d = std::min(d, (x[k] - x[i]).norm());
    return d;
  };
  std::vector<int> all(n);
  for (int i = 0; i < n; ++i) all[i] = i;
  std::vector<double> gates(n);
  for (int i = 0; i < n; ++i)
    gates[i] =
        std::max(1.0, std::min(options_.label_gate_mm, options_.neighbour_gate_fraction * nearest_among(i, all)));
  std::vector<int> take = SolveGatedAssignment(cost, gates);
  // Second pass: markers left without a candidate, among themselves, for the candidates nobody
  // took; a candidate nearer an assigned marker's measurement than this marker's prediction is
  // that marker's (a split blob), never this one's.
  std::vector<int> rows, cols;
  std::vector<char> taken(m, 0);
  for (int i = 0; i < n; ++i)
    if (take[i] >= 0)
      taken[take[i]] = 1;
    else if (has_model[i])
      rows.push_back(i);
  for (int c = 0; c < m; ++c)
    if (!taken[c]) cols.push_back(c);
  if (!rows.empty() && !cols.empty()) {
    Eigen::MatrixXd sub(rows.size(), cols.size());
    for (size_t a = 0; a < rows.size(); ++a)
      for (size_t b = 0; b < cols.size(); ++b) {
        double v = reacquire_cost(rows[a], cols[b]);
        for (int k = 0; k < n && std::isfinite(v); ++k)
          if (take[k] >= 0 && (cands[cols[b]].p - cands[take[k]].p).norm() < v) v = inf;
        sub(a, b) = v;
      }
    std::vector<double> g2;
    for (int i : rows)
      g2.push_back(std::max(
          1.0, std::min(options_.reacquire_gate_mm, options_.neighbour_gate_fraction * nearest_among(i, rows))));
    const std::vector<int> second = SolveGatedAssignment(sub, g2);
    // Far from its prediction is only believable while the body is seen: with fewer than four
    // markers where they belong (a hand over the face), a stray blob would take a hidden label.
    int first_pass = 0;
    for (int i = 0; i < n; ++i) first_pass += take[i] >= 0;
    if (first_pass >= 4)
      for (size_t a = 0; a < rows.size(); ++a)
        if (second[a] >= 0) take[rows[a]] = cols[second[a]];
  }
  // A held pose (no measured fit for more than 3 frames: a hand over the face) predicts nothing a
  // few blobs could confirm: fewer than four markers near it are strays or other markers, not
  // labels (the whole image is searched and the layout fitted again instead).
  {
    int assigned = 0;
    for (int i = 0; i < n; ++i) assigned += take[i] >= 0;
    if (assigned < 4 && unsupported_run_ > 3) take.assign(n, -1);
  }
  // Part-hidden blobs are not measurements.
  for (int i = 0; i < n; ++i)
    if (take[i] >= 0 && part_hidden(i, cands[take[i]].l, cands[take[i]].r, *pose)) take[i] = -1;
  // Labels, the body pose refitted on them, the body model.
  std::vector<Eigen::Vector3d> ab, ac;
  for (int i = 0; i < n; ++i) {
    const int l = take[i] >= 0 ? cands[take[i]].l : -1, r = take[i] >= 0 ? cands[take[i]].r : -1;
    (*relabelled)[i] = take[i] >= 0 && (l != (*lom)[i] || r != (*rom)[i]);
    (*lom)[i] = l;
    (*rom)[i] = r;
    if (take[i] >= 0) ab.push_back(body_pred[i]), ac.push_back(cands[take[i]].p);
  }
  std::vector<char> ok;
  std::optional<Rigid3d> measured_pose;
  // Four markers at least: three fit any pose exactly, so one part-hidden blob would turn it.
  if (ab.size() >= 4)
    if (const auto refit = RobustRigid(ab, ac, 2.5, &ok)) measured_pose = refit->b_from_a;
  unsupported_run_ = measured_pose ? 0 : unsupported_run_ + 1;
  if (measured_pose || unsupported_run_ <= 3) {
    // Measured, or coasting at the last velocity for a few frames (a hand passing) ...
    prev_camera_from_ref_ = camera_from_ref_;
    prev_ref_time_s_ = ref_time_s_;
    camera_from_ref_ = measured_pose ? *measured_pose : *pose;
    ref_time_s_ = time_s;
  } else {
    // ... then held still: no velocity.
    prev_camera_from_ref_ = camera_from_ref_;
    prev_ref_time_s_ = ref_time_s_ - 1.0;
  }
  // Too little of the face assigned: look for it in the whole image again next frame.
  if (ab.size() < 4) {
    ++nothing_run_;
    refit_pending_ = true;
  } else {
    nothing_run_ = 0;
  }
  const Rigid3d final_pose = *camera_from_ref_;
  const Rigid3d ref_from_cam = final_pose.Inverse();
  for (int i = 0; i < n; ++i) {
    State& s = state_[i];
    if (take[i] < 0) {
      s.model_velocity.setZero();
      continue;
    }
    const Eigen::Vector3d now = ref_from_cam * cands[take[i]].p;
    // Body-frame velocity (expressions), damped and bounded so one bad frame cannot throw it off.
    // Learned under a measured pose only: under a held or coasting one (fewer than four labels, a
    // hand leaving the face while the head turned) `now` carries the pose's error, not the marker's.
    Eigen::Vector3d v = Eigen::Vector3d::Zero();
    if (measured_pose || !s.model_in_ref) {
      if (s.status == MarkerStatus::kTracked && s.model_in_ref) v = 0.7 * (now - *s.model_in_ref);
      if (v.norm() > 8.0) v *= 8.0 / v.norm();
      s.model_in_ref = now;
    }
    s.model_velocity = v;
    if (!s.template_in_ref) s.template_in_ref = now;
    const MarkerCandidate& l = lc[cands[take[i]].l];
    const MarkerCandidate& r = rc[cands[take[i]].r];
    s.area_left_px = l.area_px;
    s.area_right_px = r.area_px;
    s.facing_left = facing(i, final_pose, Eigen::Vector3d::Zero());
    s.facing_right = facing(i, final_pose, right_centre_in_left);
    const Eigen::Vector3d& gain = adaptation_.baked_gain_bgr();
    s.faint_left = l.faint;
    s.faint_right = r.faint;
    if (!l.faint) {
      s.elongation_left = l.elongation;
      if (l.marker_bgr.sum() > 0) s.colour_left = l.marker_bgr, s.colour_gain = gain;
    }
    if (!r.faint) {
      s.elongation_right = r.elongation;
      if (r.marker_bgr.sum() > 0) s.colour_right = r.marker_bgr, s.colour_gain = gain;
    }
    s.single_view_run = 0;
    if (measured_pose && std::min(s.facing_left, s.facing_right) >= 0.45 && !l.faint && !r.faint)
      s.well_seen_in_ref = now;
  }
  if (options_.single_view && measured_pose)
    MeasureFromOneView(take, body_pred, has_model, lc, rc, lom, rom, part_hidden);
}

template <typename PartHidden>
void MarkerTracker::MeasureFromOneView(const std::vector<int>& take, const std::vector<Eigen::Vector3d>& body_pred,
                                       const std::vector<char>& has_model, const std::vector<MarkerCandidate>& lc,
                                       const std::vector<MarkerCandidate>& rc, std::vector<int>* lom,
                                       std::vector<int>* rom, const PartHidden& part_hidden) {
  // A marker tracked last frame that no stereo pair measured now, with a whole blob in one view
  // near its 3D prediction and none in the other (turned edge-on or dark there): the point on that
  // blob's ray nearest the prediction. Across the ray it is measured; along it, predicted (the
  // single-camera constraint of marker systems with a rigid-body model). Unambiguous only: the ray
  // passes within single_view_gate_mm of this marker's prediction and at least twice as far from
  // every other marker's.
  const int n = layout_.size();
  const Rigid3d& pose = *camera_from_ref_;
  std::vector<char> used_l(lc.size(), 0), used_r(rc.size(), 0);
  for (int i = 0; i < n; ++i) {
    if ((*lom)[i] >= 0) used_l[(*lom)[i]] = 1;
    if ((*rom)[i] >= 0) used_r[(*rom)[i]] = 1;
  }
  std::vector<Eigen::Vector3d> x(n);
  for (int i = 0; i < n; ++i) x[i] = pose * (state_[i].well_seen_in_ref ? *state_[i].well_seen_in_ref : body_pred[i]);
  const double gate = options_.single_view_gate_mm;
  // Nearest point to `p` on the ray of `pixel` in view `view` (left camera frame).
  auto on_ray = [&](int view, const Eigen::Vector2d& pixel, const Eigen::Vector3d& p) {
    const ViewRay ray = RayOfPixel(rig_, view, pixel);
    return ray.At(ray.DepthNearest(p));
  };
  const double near_px = options_.faint.max_offset_px + 1;
  for (int i = 0; i < n; ++i) {
    State& s = state_[i];
    if (take[i] >= 0 || !has_model[i] || s.status != MarkerStatus::kTracked ||
        s.single_view_run >= options_.single_view_max_frames) {
      if (take[i] < 0) s.single_view_run = 0;
      continue;
    }
    int found_view = -1, found = -1;
    Eigen::Vector3d point = Eigen::Vector3d::Zero();
    double offset_px = 0;
    bool other_has_blob[2] = {false, false};
    for (int view = 0; view < 2; ++view) {
      const auto px = ProjectInView(rig_, view, x[i]);
      if (!px) continue;
      const std::vector<MarkerCandidate>& cands = view == 0 ? lc : rc;
      const std::vector<char>& used = view == 0 ? used_l : used_r;
      double best = gate;
      for (size_t c = 0; c < cands.size(); ++c) {
        if (used[c] || cands[c].faint) continue;
        if ((cands[c].centre_px - *px).norm() <= near_px) other_has_blob[view] = true;
        const Eigen::Vector3d q = on_ray(view, cands[c].centre_px, x[i]);
        const double d = (q - x[i]).norm();
        if (d > best) continue;
        bool unique = true;
        for (int k = 0; k < n && unique; ++k)
          if (k != i && has_model[k])
            unique = (on_ray(view, cands[c].centre_px, x[k]) - x[k]).norm() > std::max(2 * d, gate);
        if (!unique) continue;
        best = d;
        found = static_cast<int>(c);
        found_view = view;
        point = q;
        offset_px = (cands[c].centre_px - *px).norm();
      }
      if (found_view == view) break;
    }
    // The other view must see no whole blob near the prediction: a blob there that made no pair
    // is a mismatch, not a sticker out of sight.
    if (found_view < 0 || other_has_blob[1 - found_view] ||
        part_hidden(i, found_view == 0 ? found : -1, found_view == 1 ? found : -1, pose)) {
      s.single_view_run = 0;
      continue;
    }
    (found_view == 0 ? *lom : *rom)[i] = found;
    (found_view == 0 ? used_l : used_r)[found] = 1;
    single_view_point_[i] = point;
    single_view_offset_px_[i] = offset_px;
    // The body model keeps the last stereo measurement: a one-view point's depth is that
    // prediction, and feeding it back would let it drift along the turning ray.
    s.model_velocity.setZero();
    ++s.single_view_run;
  }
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
  // Epipolar check and triangulation of markers seen in both views (raw measurements).
  std::vector<std::optional<Eigen::Vector3d>> tracked(n);
  double score_sum = 0;
  int score_count = 0;
  for (int i = 0; i < n; ++i) {
    TrackedMarker& m = out.markers[i];
    m.seen_left = lom[i] >= 0;
    m.seen_right = rom[i] >= 0;
    if (m.seen_left) m.left_px = lc[lom[i]].centre_px;
    if (m.seen_right) m.right_px = rc[rom[i]].centre_px;
    if (i < static_cast<int>(single_view_point_.size()) && single_view_point_[i] && m.seen_left != m.seen_right) {
      // Measured from one view (MeasureFromOneView): not a triangulation, so neither the light
      // adaptation, the head pose nor the neutral reference uses it.
      const Eigen::Vector3d& p = *single_view_point_[i];
      m.single_view = true;
      m.status = MarkerStatus::kTracked;
      m.raw_point_in_left_mm = p;
      m.reprojection_error_px = single_view_offset_px_[i];
      if (!m.seen_left) m.left_px = rig_.left.Project(p);
      if (!m.seen_right) m.right_px = rig_.right.Project(rig_.right_from_left * p);
      continue;
    }
    if (!(m.seen_left && m.seen_right)) continue;
    m.epipolar_distance_px = pair_memo_.EpipolarDistance(rig_, *m.left_px, *m.right_px);
    if (m.epipolar_distance_px > options_.stereo.max_epipolar_px) {
      // One of the two views took a wrong blob: trust neither this frame.
      m.seen_left = m.seen_right = false;
      m.left_px.reset();
      m.right_px.reset();
      continue;
    }
    const auto& p = pair_memo_.Triangulate(rig_, *m.left_px, *m.right_px, options_.triangulation);
    if (!p) continue;
    m.raw_point_in_left_mm = p->point_in_left_mm;
    m.reprojection_error_px = p->reprojection_error_px;
    m.status = MarkerStatus::kTracked;
    tracked[i] = p->point_in_left_mm;
    score_sum += lc[lom[i]].mean_score + rc[rom[i]].mean_score;
    score_count += 2;
  }
  // Light adaptation from the stickers tracked in both views with a small reprojection error (whole,
  // well-matched blobs): their interiors' and the skin's colours against their first frames'.
  if (options_.colour_adaptation.enabled) {
    std::vector<ColourSample> samples;
    for (int i = 0; i < n; ++i) {
      const TrackedMarker& m = out.markers[i];
      if (m.status != MarkerStatus::kTracked || m.single_view || m.reprojection_error_px > 0.7) continue;
      const MarkerCandidate& l = lc[lom[i]];
      const MarkerCandidate& r = rc[rom[i]];
      if (l.faint || r.faint) continue;
      samples.push_back({i, 0, l.marker_bgr, l.background_bgr});
      samples.push_back({i, 1, r.marker_bgr, r.background_bgr});
    }
    if (adaptation_.Update(samples)) {
      const Eigen::Vector3d& g = adaptation_.light_gain_bgr();
      detect_predicate_ = predicate_.UnderLight(cv::Vec3d(g[0], g[1], g[2]));
      adaptation_.MarkBaked();
    }
    out.light_gain_bgr = adaptation_.baked_gain_bgr();
  }
  // Colour separability: the stickers' mean predicate score against its level in the first frames.
  if (score_count > 0) {
    const double score = score_sum / score_count;
    if (score_frames_ >= 30 && score_baseline_ > 0) out.colour_score_ratio = score / score_baseline_;
    if (score_frames_ < 30) {
      score_baseline_ = (score_baseline_ * score_frames_ + score) / (score_frames_ + 1);
      ++score_frames_;
    } else if (score < options_.separability_warning * score_baseline_) {
      if (!separability_warned_) {
        char msg[200];
        std::snprintf(msg, sizeof msg,
                      "colour separability falls: the stickers' mean predicate score is %.0f of %.0f at the "
                      "start (light changed? retrain the colour)",
                      score, score_baseline_);
        out.warnings.push_back(msg);
      }
      separability_warned_ = true;
    } else if (score > 0.8 * score_baseline_) {
      separability_warned_ = false;
    }
  }
  // Head pose from the tracked anchors (raw positions).
  std::vector<std::optional<Eigen::Vector3d>> anchors_now;
  for (int a : anchors_) anchors_now.push_back(tracked[a]);
  std::optional<HeadPose> pose;
  if (neutral_.ready() || options_.head.method == HeadFrameMethod::kPaperAnchors) {
    const std::vector<Eigen::Vector3d> neutral_anchors =
        neutral_.ready() ? neutral_.AnchorsInHead() : std::vector<Eigen::Vector3d>{};
    HeadPoseOptions ho = options_.head;
    pose = EstimateHeadPose(anchors_now, neutral_anchors, paper_order_in_anchors_ ? &*paper_order_in_anchors_ : nullptr,
                            anchor_names_, ho, last_camera_from_head_);
  } else if (paper_order_in_anchors_) {
    // Before the neutral reference exists, the paper's construction gives a provisional frame.
    HeadPoseOptions ho = options_.head;
    ho.method = HeadFrameMethod::kPaperAnchors;
    pose = EstimateHeadPose(anchors_now, {}, &*paper_order_in_anchors_, anchor_names_, ho);
  }
  std::optional<Rigid3d> raw_head;
  if (pose) {
    raw_head = pose->camera_from_head;
    for (const std::string& w : pose->warnings) out.warnings.push_back(w);
    if (options_.relabel_3d && camera_from_ref_) ref_from_head_ = camera_from_ref_->Inverse() * *raw_head;
  } else if (options_.relabel_3d && camera_from_ref_ && ref_from_head_ && unsupported_run_ == 0) {
    // Anchors hidden (a hand): the head frame follows the body fit of the markers still seen
    // (a measured fit only: a coasting or held body pose is no head pose).
    raw_head = *camera_from_ref_ * *ref_from_head_;
  }
  if (raw_head) last_camera_from_head_ = raw_head;
  const bool head_filter = options_.filter_in_head_frame;
  std::optional<Rigid3d> head;  // filtered
  if (raw_head)
    head = head_filter ? pose_filter_.Update(*raw_head, time_s) : *raw_head;
  else
    pose_filter_.Reset();
  out.raw_camera_from_head = raw_head;
  out.camera_from_head = head;
  const std::optional<Rigid3d> camera_from_head = head ? head : last_camera_from_head_;

  int lost_count = 0;
  for (int i = 0; i < n; ++i) {
    State& s = state_[i];
    TrackedMarker& m = out.markers[i];
    if (m.status == MarkerStatus::kTracked) {
      // The filter runs on the head-frame position (divergence), never on the camera-frame one.
      if (head_filter && raw_head) {
        const Eigen::Vector3d in_head = raw_head->Inverse() * *m.raw_point_in_left_mm;
        m.point_in_left_mm = *head * s.filter.Update(in_head, time_s);
      } else if (head_filter) {
        s.filter.Reset();
        m.point_in_left_mm = m.raw_point_in_left_mm;
      } else {
        m.point_in_left_mm = s.filter.Update(*m.raw_point_in_left_mm, time_s);
      }
      s.carried_run = 0;
      s.last_in_camera = m.point_in_left_mm;
      if (out.camera_from_head) s.last_in_head = out.camera_from_head->Inverse() * *m.point_in_left_mm;
    } else {
      s.filter.Reset();
      ++s.carried_run;
      // Carry the last position along with the head (paper: "the previous marker position is
      // carried through"): with the body model, its body-frame position under this frame's body
      // pose; else its last head-frame position, or its last camera-frame position.
      std::optional<Eigen::Vector3d> carried;
      if (options_.relabel_3d && camera_from_ref_ && s.model_in_ref)
        carried = *camera_from_ref_ * *s.model_in_ref;
      else if (s.last_in_head && camera_from_head)
        carried = *camera_from_head * *s.last_in_head;
      else if (s.last_in_camera)
        carried = s.last_in_camera;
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
    // Search centre for the next frame without the body model: a marker seen in this frame and
    // the last one moves on at its image velocity (constant-velocity prediction; only the search
    // centre, never a position).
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
    if (m.status == MarkerStatus::kTracked)
      ++st.tracked;
    else if (m.status == MarkerStatus::kCarried)
      ++st.carried;
    else
      ++st.lost, ++lost_count;
  }
  // Neutral reference (from the raw positions), then divergences (paper, sec. 4).
  if (!neutral_.ready() && neutral_.Add(tracked)) {
    // The head frame changes to the neutral's: filters restart in it.
    for (State& s : state_) s.filter.Reset();
    pose_filter_.Reset();
  }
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
    if (lom[i] < 0)
      return "no candidate within " + std::to_string(snap_radius_px) + " px of the click for '" +
             layout_.markers[i].name + "' in the left view";
  }
  if (!right_clicks.empty()) {
    for (int i = 0; i < n; ++i) {
      rom[i] = snap(last_right_, right_clicks[i], used_r);
      if (rom[i] < 0)
        return "no candidate within " + std::to_string(snap_radius_px) + " px of the click for '" +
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
