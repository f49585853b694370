// The Map step (paper sec. 6.1): which mesh vertex each marker belongs to, and the RBF from the
// neutral markers (head frame) onto those vertices. Select a marker, click its vertex on the face;
// auto-suggest from the layout and accept or fix each proposal; fit the RBF; save/load the setup.
// The markers come from the Track step's neutral (live) or from a marker take (a file or the
// virtual subject) so the step works without cameras.
#pragma once

#include <Eigen/Core>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "app/studio/perform_take.h"
#include "facecap/perform/correspondences.h"
#include "facecap/perform/rbf.h"

namespace facecap::app {

struct Studio;

// Where the markers being mapped come from.
enum class MarkerSource { kTake, kLive };

// A proposal's review state, per marker.
enum class PairState { kNone, kSuggested, kAccepted, kManual };

struct MapStepState {
  MarkerSource source = MarkerSource::kTake;
  std::shared_ptr<const MarkerTake> take;   // a loaded marker file or the synthetic take
  std::string take_path_field;
  bool loading_take = false;
  // The markers being mapped (from the take or the Track step's neutral), layout order.
  std::vector<std::string> names;
  std::vector<bool> anchors;
  std::vector<Eigen::Vector3d> neutral_in_head_mm;  // NaN = never seen
  perform::Correspondences correspondences;
  std::vector<PairState> pair_state;
  std::vector<double> suggested_distance_mm;        // from the last auto-suggest (NaN if none)
  int selected = -1;                                // the marker a click assigns
  bool suggesting = false;
  // mesh_from_head similarity used to draw the neutral markers on the mesh (x_mesh = s R x + t).
  bool has_alignment = false;
  double align_scale = 1.0;
  Eigen::Matrix3d align_R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d align_t_mm = Eigen::Vector3d::Zero();
  // RBF (sec. 6.1).
  int kernel = 0;                                    // index into perform::RbfKernel
  float smoothing = 0.f;
  std::optional<perform::Rbf3d> rbf;
  perform::RbfFitSummary rbf_summary;
  // Setup file.
  std::string setup_path_field = "facecap_setup.json";
  // Rig transfer for a mesh with no rig.
  bool transferring_rig = false;
  // Bumped whenever correspondences, neutral or RBF change (the Perform step rebuilds its pipeline).
  int revision = 0;
  // Start-up automation (studio --markers): auto-suggest, accept all and fit once possible.
  bool auto_setup = false;
  bool auto_transfer_tried = false;
  bool auto_await_live = false;      // studio --markers live: wait for the Track step's neutral  // the automation carries the default rig at most once
  std::string pending_setup;  // loaded once the rig exists and any pending take is in (studio --setup)
  std::string pending_take;  // loaded once the face's rig exists (studio --markers)
  bool show_labels = true;
};

void DrawMapStep(Studio& studio);
void TickMapStep(Studio& studio);

// Loads a marker take on a worker ("synth" = the virtual subject on the current face).
void SubmitLoadTake(Studio& studio, const std::string& path_or_synth);
// The mapping is ready to perform: at least 4 pairs and a fitted RBF.
bool MapReady(const Studio& studio);
// True while the Map step's start-up automation still has work (for the screenshot mode).
bool MapBusy(const Studio& studio);

}  // namespace facecap::app
