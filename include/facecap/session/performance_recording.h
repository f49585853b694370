// A recorded performance: per frame the solved contractions (muscles, then the jaw in rad), the
// markers that drove them (head frame) and the IK's residuals; what the Export step writes.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cmath>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "facecap/core/frame_spool.h"
#include "facecap/face/expressions.h"
#include "facecap/perform/arkit_channels.h"
#include "facecap/perform/character.h"
#include "facecap/perform/corrective_layer.h"
#include "facecap/perform/performance_pipeline.h"

namespace facecap::session {

struct RecordedFrame {
  int64_t index = 0;
  double time_s = 0;
  std::vector<double> dofs;
  std::vector<std::optional<Eigen::Vector3d>> markers_in_head_mm;
  std::vector<Eigen::Vector3d> targets_mm;  // IK targets, mesh frame (NaN if unused)
  std::vector<double> residual_mm;          // per marker (NaN if unused)
  double ik_rms_mm = 0;
  int ik_iterations = 0;
  int markers_used = 0;           // markers that drove the IK (0: the IK had nothing to fit)
  perform::StageTimings timings;  // map, IK, deform (ms)
  // The corrective layer's residuals and flags (PerformedFrame's): with the recording's layer they
  // make the output mesh again from the DOFs; empty when no layer ran.
  std::vector<Eigen::Vector3d> corrective_residual_mm;
  std::vector<bool> corrective_used;
  double muscle_weight = 1.0;  // the share of the muscles' displacement the output kept (PerformedFrame's)
  std::vector<Eigen::Vector3d> corrective_motion_mm;  // the motion whose untrusted share was spread (PerformedFrame's)
  int64_t skin_frame = -1;                    // the simulated skin's frame in PerformanceRecording::skins, or -1 (none)
  std::optional<perform::ArkitValues> arkit;  // the 52 ARKit channels (none when the mapper could not be built)
  face::ExpressionEstimate expression;
  // The head's rigid motion (perform/head_motion.h: world_from_mesh, translation from the first
  // frame's); measured on live runs, identity for a marker take (head_tracked false).
  bool head_tracked = false;
  Eigen::Quaterniond head_rotation = Eigen::Quaterniond::Identity();
  Eigen::Vector3d head_translation_mm = Eigen::Vector3d::Zero();
  Eigen::Vector3d head_yaw_pitch_roll_rad = Eigen::Vector3d::Zero();
  std::vector<double> character_weights;   // a character's own blendshape weights (Session::LoadCharacter), or empty
  double character_rms_mm = std::nan("");  // their fit at the markers (NaN: no marker used)
};

struct PerformanceRecording {
  std::vector<std::string> dof_names;
  std::vector<std::string> marker_names;
  double rate_hz = 30;
  std::string source;  // the marker file, "synthetic" or "live"
  // The character whose weights the frames carry (the .glb export writes its own targets); null: none.
  std::shared_ptr<const perform::Character> character;
  // The corrective layer the frames' residuals are spread with (null: none ran).
  std::shared_ptr<const perform::CorrectiveLayer> corrective;
  int replay_slips = 0;  // ProcessOptions::realtime: frames sent later than their time
  // The simulated skins (ProcessOptions::simulate_tissue), one frame of 3 floats per vertex each,
  // spilled to a temporary file (213 kB a frame for the default face); null when none were kept.
  std::shared_ptr<const FrameSpool> skins;
  std::vector<RecordedFrame> frames;
  int frame_count() const { return static_cast<int>(frames.size()); }
  double duration_s() const { return frames.size() < 2 ? 0.0 : frames.back().time_s - frames.front().time_s; }
};

}  // namespace facecap::session
