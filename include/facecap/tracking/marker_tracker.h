// The tracking stage (paper, sec. 4 and Algorithm 1): per stereo frame, candidate detection
// (whole image until the template exists, then only windows around the template's markers),
// template initialisation (automatic from the layout, or by clicks), gated one-to-one
// assignment of candidates to markers in each view, epipolar check, triangulation, temporal
// filtering, the head frame, the neutral reference and per-marker divergences.
//
// Marker status per frame: tracked (assigned in both views, epipolar-consistent, triangulated);
// carried (not seen in both views: its last position in the head frame is carried along with the
// head, or its last camera-frame position when no head pose is known); lost (carried for more than
// max_carried_frames, or never initialised: no 3D position). A carried or lost marker is searched
// for around its predicted projection and re-acquired when a candidate falls within its gate.
//
// Labels that cannot drift (issue 11, TrackerOptions::relabel_3d): the markers form a body whose
// pose (camera_from_ref, a robust rigid fit of the measured markers to their last positions in the
// body frame) is predicted from its velocity, so every search window moves with the head. Each
// frame every triangulated candidate (the per-view labels' and any other epipolar pair) is
// assigned in 3D to the markers' predicted positions (gated Hungarian, two passes as in the
// views), so a label that took another marker's blob is dropped and re-assigned, and a marker
// that reappears is tracked the first frame both views see it whole (a blob much smaller than the
// marker's last one is a part-hidden marker, not a measurement). When too few markers fit the
// body for a few frames, the layout is fitted again (template initialisation) instead of carrying
// a wrong pose.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <nlohmann/json_fwd.hpp>
#include <optional>
#include <string>
#include <vector>

#include "facecap/capture/stereo_frame.h"
#include "facecap/core/camera.h"
#include "facecap/tracking/colour_adaptation.h"
#include "facecap/tracking/colour_predicate.h"
#include "facecap/tracking/cut_blob.h"
#include "facecap/tracking/epipolar_faint_search.h"
#include "facecap/tracking/faint_marker.h"
#include "facecap/tracking/head_frame.h"
#include "facecap/tracking/layout_fit.h"
#include "facecap/tracking/marker_detector.h"
#include "facecap/tracking/marker_layout.h"
#include "facecap/tracking/neutral_reference.h"
#include "facecap/tracking/stereo_matching.h"
#include "facecap/tracking/stereo_pair_memo.h"
#include "facecap/tracking/temporal_filter.h"
#include "facecap/tracking/triangulation.h"

namespace facecap {

enum class MarkerStatus { kTracked, kCarried, kLost };
const char* MarkerStatusName(MarkerStatus status);  // "tracked", "carried", "lost"

// One marker in one frame.
struct TrackedMarker {
  MarkerStatus status = MarkerStatus::kLost;
  bool relabelled = false;                              // the 3D assignment changed or restored its label
  bool seen_left = false, seen_right = false;           // assigned a candidate in that view this frame
  std::optional<Eigen::Vector2d> left_px, right_px;     // detected, else predicted (distorted pixels)
  std::optional<Eigen::Vector3d> point_in_left_mm;      // filtered, left camera frame
  std::optional<Eigen::Vector3d> raw_point_in_left_mm;  // triangulated, before the filter
  std::optional<Eigen::Vector3d> point_in_head_mm;
  std::optional<Eigen::Vector3d> divergence_mm;  // point_in_head - neutral_in_head
  double reprojection_error_px = -1;             // -1 unless tracked
  double epipolar_distance_px = -1;              // -1 unless seen in both views
  // Tracked from one view only (TrackerOptions::single_view): the point lies on that view's ray,
  // its depth along the ray from the 3D prediction; reprojection_error_px is then the pixel
  // distance between the blob and the prediction's projection.
  bool single_view = false;
};

struct TrackedFrame {
  int64_t index = 0;
  double time_s = 0;
  bool template_initialised = false;
  std::vector<TrackedMarker> markers;           // layout order
  std::optional<Rigid3d> camera_from_head;      // filtered like the head-frame positions
  std::optional<Rigid3d> raw_camera_from_head;  // from this frame's anchors, before the filter
  bool neutral_ready = false;
  std::vector<MarkerCandidate> left_candidates, right_candidates;  // for the overlays
  std::vector<std::string> warnings;                               // sliding anchors, re-initialisation ...
  // Colour (issue 11): the light the predicate is adapted to (against the first frames'), and the
  // stickers' mean predicate score against its level in the first frames (0 until known): the
  // separability the user is warned about when it falls.
  Eigen::Vector3d light_gain_bgr{1, 1, 1};
  double colour_score_ratio = 0;
};

// Per-marker frame counts since the template was (re-)initialised.
struct MarkerStats {
  int64_t tracked = 0, carried = 0, lost = 0;
  int64_t frames() const { return tracked + carried + lost; }
  double GapPercent() const { return frames() ? 100.0 * (carried + lost) / frames() : 0.0; }
};

// Options for MarkerTracker (serialisable with the setup file).
struct TrackerOptions {
  DetectionOptions detection;
  StereoMatchOptions stereo;
  TriangulationOptions triangulation;
  LayoutFitOptions layout_fit;
  FilterSettings filter;
  HeadPoseOptions head;
  ColourAdaptationOptions colour_adaptation;  // light adaptation of the predicate (issue 11)
  double search_radius_px = 24;               // half-size of the window searched around a marker
  double reacquire_radius_px = 40;            // ... around a lost marker
  double max_jump_px = 20;                    // assignment gate: farthest a marker moves between frames
  double neighbour_gate_fraction = 0.45;      // gate <= this x distance to the nearest other marker
  int max_carried_frames = 45;                // carried longer than this: lost
  int neutral_frames = 30;                    // frames averaged into the neutral reference
  bool auto_initialise = true;                // initialise when the layout's count is seen in both views
  bool region_search = true;                  // false: search the whole image every frame
  int reinitialise_after_lost_frames = 30;    // every marker lost this long: back to full search
  // Filter head-frame positions and the head pose (issue 11); false = camera-frame positions (the paper).
  bool filter_in_head_frame = true;
  // Labels from the 3D body model (issue 11); false = the paper's per-view labelling only.
  bool relabel_3d = true;
  double label_gate_mm = 8;            // 3D assignment gate (first pass), at most 0.45 x the distance
                                       // between two markers' predictions
  double reacquire_gate_mm = 15;       // second pass: markers left without a candidate
  double max_divergence_mm = 35;       // farthest a marker moves from its place at initialisation (body frame)
  double min_area_ratio = 0.45;        // a blob smaller than this x the marker's last area is part-hidden
  int refit_after_frames = 3;          // the body fits fewer than 3 markers this long: fit the layout again
  int init_max_missing = 2;            // initialise with up to this many markers unseen (relabel_3d)
  int body_refit_min_markers = 5;      // after a broken fit, the learned body model is fitted to this
  double body_refit_max_rms_mm = 5.0;  // many markers at least, within this RMS (relabel_3d)
  // Faint stickers (edge-on, blurred: no pixel passes the predicate) looked for by their colour
  // contrast at the predicted pixel in one view while the other sees them (relabel_3d only).
  bool faint_search = true;
  FaintMarkerOptions faint;
  double faint_gate_mm = 3;           // a faint candidate is taken only this near the 3D prediction
  double faint_min_elongation = 1.0;  // ... for a marker whose last whole blob in that view was this
                                      // elongated (turning edge-on: a disc at >= 48 deg)
  // Where that search finds nothing and the other view has a whole blob for the marker: a search
  // along that blob's epipolar segment, within epipolar_gate_mm of the prediction in depth
  // (epipolar_faint_search.h); such a candidate is taken within epipolar_gate_mm of the prediction.
  bool epipolar_search = true;
  EpipolarSearchOptions epipolar;
  double epipolar_gate_mm = 3;
  // Stickers part-hidden by an occluder (issue 11, session 8; relabel_3d only): a labelled whole
  // blob whose outline an occluder touches on one side is measured at the centre of the ellipse
  // fitted to its uncut outline (cut_blob.h), not at its visible part's centroid.
  bool cut_centre = true;
  CutBlobOptions cut;
  int cut_recheck_frames = 8;  // a blob found whole is looked at again after this many frames (x2, x4 in a row)
  // One-view measurements (issue 11, session 6): a tracked marker that one view loses (edge-on,
  // dark) while the other still sees its blob is measured on that blob's ray, at the ray's point
  // nearest its 3D prediction (the two directions across the ray measured, the depth along it
  // predicted); flagged TrackedMarker::single_view, never used for the body pose or the neutral.
  bool single_view = false;           // off by default: see docs/tracking.md, "One-view measurements"
  double single_view_gate_mm = 2.0;   // the ray passes this near the marker's 3D prediction at most
  int single_view_max_frames = 10;    // consecutive one-view frames before a stereo measurement is needed
  double separability_warning = 0.6;  // warn when the stickers' mean predicate score falls below
                                      // this fraction of its value in the first frames
  void Check() const;                 // throws facecap::Error naming the bad field
  // The paper's configuration (sec. 4): mean of 3 on camera-frame positions, per-view labels only.
  static TrackerOptions Paper();
  nlohmann::json ToJson() const;
  static TrackerOptions FromJson(const nlohmann::json& json, const std::string& source);
};

class MarkerTracker {
 public:
  // Throws facecap::Error for an invalid rig, layout or untrained predicate.
  MarkerTracker(StereoRig rig, MarkerLayout layout, ColourPredicate predicate, TrackerOptions options = {});

  // One stereo frame (BGR). Throws facecap::Error for images that are empty, not BGR or not the
  // rig's size.
  TrackedFrame Process(const StereoFrame& frame);
  TrackedFrame Process(const cv::Mat& left_bgr, const cv::Mat& right_bgr, int64_t index, double time_s);

  // Initialises the template from clicks in layout order on the last processed frame: each click
  // snaps to the nearest candidate within snap_radius_px. right_clicks may be empty: the right
  // view is then matched by the epipolar constraint. Returns an error message, or nullopt on success.
  std::optional<std::string> InitialiseFromClicks(const std::vector<Eigen::Vector2d>& left_clicks,
                                                  const std::vector<Eigen::Vector2d>& right_clicks,
                                                  double snap_radius_px = 8);
  void ResetTemplate();             // back to full-image search and (auto) initialisation
  void CaptureNeutral(int frames);  // re-record the neutral reference from the next frame on

  bool initialised() const { return initialised_; }
  const std::vector<MarkerStats>& stats() const { return stats_; }
  const MarkerLayout& layout() const { return layout_; }
  const StereoRig& rig() const { return rig_; }
  const TrackerOptions& options() const { return options_; }
  const ColourPredicate& predicate() const { return predicate_; }  // as trained
  // What detection uses now: the trained predicate under the adapted light.
  const ColourPredicate& adapted_predicate() const { return detect_predicate_; }
  void set_predicate(
      ColourPredicate predicate);  // after retraining (the light adaptation restarts); throws if untrained
  // Changes the temporal filter from the next frame on (each marker's filter restarts); keeps the
  // template, stats and neutral. Throws facecap::Error for invalid settings.
  void set_filter(const FilterSettings& filter);
  const NeutralReference& neutral() const { return neutral_; }

 private:
  struct State {
    bool known = false;                                              // part of an initialised template
    Eigen::Vector2d pred_left{0, 0}, pred_right{0, 0};               // search centres for the next frame
    std::optional<Eigen::Vector2d> last_seen_left, last_seen_right;  // detections in the last frame
    std::optional<Eigen::Vector3d> last_in_camera, last_in_head;
    int carried_run = 0;
    MarkerStatus status = MarkerStatus::kLost;
    PointFilter filter{FilterSettings{}};
    // The 3D body model (relabel_3d): last measured position in the body frame, its change over
    // the last frame (velocity, when measured in both), the position at initialisation, the last
    // blob areas.
    std::optional<Eigen::Vector3d> model_in_ref;
    Eigen::Vector3d model_velocity{0, 0, 0};
    std::optional<Eigen::Vector3d> template_in_ref;
    std::optional<Eigen::Vector3d> predicted_in_camera;  // this frame's prediction
    double area_left_px = 0, area_right_px = 0;
    double facing_left = 0, facing_right = 0;  // |cos| of its normal to each camera then (0: unknown)
    // Last whole (predicate-found) blob per view: its elongation and interior colour, for the
    // faint-marker search when it turns edge-on (faint_marker.h).
    double elongation_left = 1, elongation_right = 1;
    std::optional<Eigen::Vector3f> colour_left, colour_right;
    bool faint_left = false, faint_right = false;     // its last measurement's blob in that view was faint
    Eigen::Vector3d colour_gain{1, 1, 1};             // the adapted light when they were seen
    int single_view_run = 0;                          // consecutive frames measured from one view
    std::optional<Eigen::Vector3d> well_seen_in_ref;  // last stereo position facing both cameras (|cos| >= 0.45)
  };
  // The 3D stages of relabel_3d: assignment of all triangulated candidates to the predictions.
  void AssignInThreeD(std::vector<int>* left_of_marker, std::vector<int>* right_of_marker,
                      const std::vector<MarkerCandidate>& left, const std::vector<MarkerCandidate>& right,
                      double time_s, std::vector<char>* relabelled, std::vector<std::string>* warnings);
  std::optional<Rigid3d> PredictedBodyPose(double time_s) const;
  // One-view measurements of markers no stereo pair measured (TrackerOptions::single_view).
  template <typename PartHidden>
  void MeasureFromOneView(const std::vector<int>& take, const std::vector<Eigen::Vector3d>& body_pred,
                          const std::vector<char>& has_model, const std::vector<MarkerCandidate>& left,
                          const std::vector<MarkerCandidate>& right, std::vector<int>* left_of_marker,
                          std::vector<int>* right_of_marker, const PartHidden& part_hidden);
  // Appends faint candidates (FindFaintMarker) for markers predicted in 3D whose blob one view misses.
  // The per-view labels (lom, rom) name the whole blob an epipolar search starts from.
  void AddFaintCandidates(const cv::Mat& left, const cv::Mat& right, const std::vector<Eigen::Vector2d>& pl,
                          const std::vector<Eigen::Vector2d>& pr, const std::vector<int>& lom,
                          const std::vector<int>& rom, std::vector<MarkerCandidate>* lc,
                          std::vector<MarkerCandidate>* rc);
  // Moves each labelled whole blob an occluder cuts to its sticker's centre (FitCutBlob).
  // A marker/view found whole is looked at again only every cut_recheck_frames (the fit costs
  // ~15 us, and a lip next to a whole sticker passes its cheap gate every frame).
  void CorrectCutBlobs(const cv::Mat& left, const cv::Mat& right, const std::vector<int>& lom,
                       const std::vector<int>& rom, std::vector<MarkerCandidate>* lc, std::vector<MarkerCandidate>* rc);
  std::vector<std::array<int, 2>> cut_wait_;     // per marker and view: frames to skip before the next look
  std::vector<std::array<int, 2>> cut_refused_;  // ... and looks refused in a row (the wait doubles, to 4x)
  // Assignment of candidates (indices) to markers in both views, then the shared 3D stages.
  TrackedFrame Finish(int64_t index, double time_s, const std::vector<int>& left_of_marker,
                      const std::vector<int>& right_of_marker, std::vector<MarkerCandidate> left,
                      std::vector<MarkerCandidate> right);
  std::vector<int> AssignView(const std::vector<Eigen::Vector2d>& predicted,
                              const std::vector<MarkerCandidate>& candidates) const;
  // After the body fit broke (a hand over the face), when too few markers are seen for the
  // layout fit: the body model learned so far fitted to the whole image's triangulated pairs
  // (>= body_refit_min_markers of them); sets the per-view labels and the body pose.
  bool TryFitBodyModel(const std::vector<MarkerCandidate>& left, const std::vector<MarkerCandidate>& right,
                       std::vector<int>* left_of_marker, std::vector<int>* right_of_marker);
  bool TryAutoInitialise(const std::vector<MarkerCandidate>& left, const std::vector<MarkerCandidate>& right,
                         std::vector<int>* left_of_marker, std::vector<int>* right_of_marker);

  StereoRig rig_;
  MarkerLayout layout_;
  ColourPredicate predicate_;
  ColourPredicate detect_predicate_;  // predicate_ under the adapted light
  TrackerOptions options_;
  ColourAdaptation adaptation_;
  std::vector<int> anchors_;
  std::vector<std::string> anchor_names_;
  std::optional<std::array<int, 4>> paper_order_;  // layout indices
  std::optional<std::array<int, 4>> paper_order_in_anchors_;
  MarkerDetector detector_;
  StereoPairMemo pair_memo_;  // this frame's epipolar distances and triangulations, each computed once
  NeutralReference neutral_;
  std::vector<State> state_;
  // This frame's one-view measurements (AssignInThreeD -> Finish), left camera frame.
  std::vector<std::optional<Eigen::Vector3d>> single_view_point_;
  std::vector<double> single_view_offset_px_;
  std::vector<MarkerStats> stats_;
  std::optional<Rigid3d> last_camera_from_head_;
  bool initialised_ = false;
  int all_lost_run_ = 0;
  std::vector<MarkerCandidate> last_left_, last_right_;
  double last_time_s_ = 0;
  // Body pose (relabel_3d): this and the previous frame's camera_from_ref, their times.
  std::optional<Rigid3d> camera_from_ref_, prev_camera_from_ref_;
  double ref_time_s_ = 0, prev_ref_time_s_ = 0;
  std::optional<Rigid3d> ref_from_head_;  // the head frame in the body frame, when both were known
  int broken_run_ = 0;                    // frames the body fitted fewer than 3 markers
  int unsupported_run_ = 0;               // frames the body pose had no measured fit
  int nothing_run_ = 0;                   // frames no marker was assigned
  std::optional<LayoutFit> init_fit_;     // the last (re-)initialisation's layout fit
  bool refit_pending_ = false;            // fit the layout again on the next frame
  // The body model before a refit (body frame of then), for the markers the refit does not see.
  std::vector<std::optional<Eigen::Vector3d>> prior_model_in_ref_, prior_template_in_ref_;
  PoseFilter pose_filter_{FilterSettings{}};
  double score_baseline_ = 0;  // mean predicate score of tracked stickers, first frames
  int score_frames_ = 0;
  bool separability_warned_ = false;
};

}  // namespace facecap
