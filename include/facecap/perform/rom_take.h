// A range-of-motion (ROM) take for the per-actor rig fit (issue 12, item 2): the actor holds a
// neutral and a handful of expressions in front of the cameras; the tracker writes the markers
// (head frame, io/marker_csv.h). Each hold, a range of frames, is averaged into one pose; the
// poses are carried into mesh space as the performance pipeline carries its IK targets
// (rest vertex + RBF(marker) - RBF(neutral), paper sec. 6.1) and handed to FitRigToActor.
// The holds are given as frame ranges ("30-45,smile:60-75") or found in the take: runs of frames
// in which no marker moves (a hold) and some marker is away from the neutral.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "facecap/core/mesh.h"
#include "facecap/face/face_model.h"
#include "facecap/perform/actor_rig_fit.h"
#include "facecap/perform/correspondences.h"
#include "facecap/perform/rbf.h"

namespace facecap::perform {

// Frames x markers, head frame mm; nullopt = not tracked in that frame.
using MarkerFrames = std::vector<std::vector<std::optional<Eigen::Vector3d>>>;

// An inclusive range of frame numbers (the marker CSV's `frame` column), with a name for reports.
struct FrameRange {
  std::string name;
  int64_t first = 0, last = 0;
  std::string ToString() const;  // "name:first-last" ("first-last" without a name)
};

// Parses "30-45,smile:60-75,90": comma-separated ranges, each "first-last" or one frame number,
// optionally prefixed by "name:". Unnamed ranges are called hold_1, hold_2, ... Throws
// facecap::Error naming `where` and the item for a malformed number, last < first or an empty list.
std::vector<FrameRange> ParseFrameRanges(const std::string& text, const std::string& where);

struct HoldDetectionOptions {
  double still_mm_per_frame = 0.25;  // a frame is still when no seen marker moved more than this from the last
  int min_frames = 6;                // a hold is at least this many still frames in a row
  int trim_frames = 1;               // frames dropped at each end of a hold (the approach, the release)
  double min_move_mm = 1.0;          // a hold whose markers all stay within this of the neutral is a neutral, skipped
  bool IsValid(std::string* error) const;
};

// The held poses of a take (frame_numbers parallel to frames, increasing), named hold_1, hold_2,
// ... in take order. A frame where fewer than half the markers are seen breaks a hold. Throws
// facecap::Error for mismatched sizes or invalid options.
std::vector<FrameRange> DetectHolds(const MarkerFrames& frames, const std::vector<int64_t>& frame_numbers,
                                    const std::vector<Eigen::Vector3d>& neutral_in_head_mm,
                                    const HoldDetectionOptions& options = {});

// Each marker's mean position over the take's frames within `range` (NaN for a marker seen in
// fewer than `min_coverage` of them). Throws facecap::Error naming the range when the take has no
// frame in it.
std::vector<Eigen::Vector3d> MeanPose(const MarkerFrames& frames, const std::vector<int64_t>& frame_numbers,
                                      const FrameRange& range, double min_coverage = 0.5);

// What to fit from: the neutral's frames (none: the neutral given to FitRigToRomTake) and the holds
// (given, or detected when `holds` is empty).
struct RomDescription {
  std::optional<FrameRange> neutral;
  std::vector<FrameRange> holds;
  HoldDetectionOptions detection;
};

struct RomFit {
  face::MuscleRig rig;  // the fitted rig (same muscles and order as the face's)
  ActorFitSummary summary;
  FrameRange neutral;                // the neutral used (name "neutral"; first = last = -1: the given one)
  std::vector<FrameRange> holds;     // the holds fitted to
  std::vector<std::string> markers;  // the take's markers that took part (paired with a vertex)
  // A record for the setup file ("actor_fit"): the take, the ranges, the residuals.
  nlohmann::json ToJson(const std::string& take_path) const;
};

// The whole calibration from a tracked take: the neutral and each hold averaged (MeanPose), the
// held poses carried into mesh space through `marker_to_mesh` relative to the neutral, then
// FitRigToActor on the markers `correspondences` pairs with a vertex (matched to `take_names` by
// name). `neutral_in_head_mm` (take order; NaN = unknown) is used when rom.neutral is not given.
// Throws facecap::Error when no hold is found or given, fewer than 3 paired markers are seen in the
// neutral, or the inputs disagree in size.
RomFit FitRigToRomTake(const face::FaceModel& face, const Correspondences& correspondences, const Rbf3d& marker_to_mesh,
                       const std::vector<std::string>& take_names, const MarkerFrames& frames,
                       const std::vector<int64_t>& frame_numbers,
                       const std::vector<Eigen::Vector3d>& neutral_in_head_mm, const RomDescription& rom,
                       const ActorFitOptions& options = {});

}  // namespace facecap::perform
