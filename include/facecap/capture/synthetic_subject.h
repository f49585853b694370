// The synthetic virtual subject: the project's ground truth for every later stage. A CPU renderer
// (no GL) draws a shaded face mesh with a z-buffer, coloured sticker discs on chosen vertices
// (anti-aliased by supersampled exact coverage, hidden when facing away or occluded), and an
// optional hand-like occluder, from two virtual cameras of a known StereoRig (distortion included),
// with a known rigid head motion and a caller-supplied per-frame deformation. Each frame comes
// with its truth. Deterministic: the same options, seed and callbacks give identical images.
#pragma once

#include <Eigen/Core>
#include <functional>
#include <memory>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "facecap/capture/marker_layout.h"
#include "facecap/capture/stereo_frame.h"
#include "facecap/core/camera.h"
#include "facecap/core/mesh.h"

namespace facecap {

// A virtual stereo rig like the paper's pair of Fire-i cameras (4.3 mm lens, 640x480): two
// cameras `baseline_mm` apart, each turned inwards by vergence_rad / 2, slightly different
// intrinsics, mild radial distortion.
struct VirtualRigOptions {
  int width_px = 640, height_px = 480;
  double focal_px = 770;  // left camera; the right one is 0.6 % longer
  std::array<double, 5> dist = {-0.08, 0.05, 0.0, 0.0, 0.0};
  double baseline_mm = 120;
  double vergence_rad = 0.15;  // total angle between the optical axes
  void Check() const;          // throws facecap::Error naming the bad option
};
// The rig and the pose of the rig-centre frame (midway between the cameras, z forward).
struct VirtualRig {
  StereoRig rig;
  Rigid3d left_from_centre;
};
VirtualRig MakeVirtualRig(const VirtualRigOptions& options = {});

// The hand-like occluder: a palm (ellipse) with four fingers (capsules), flat, parallel to the
// image planes, passing across the face from left to right between two frames.
struct OccluderOptions {
  bool enabled = false;
  int64_t first_frame = 10;          // enters at the left edge of the face
  int64_t last_frame = 30;           // leaves at the right edge
  double in_front_of_face_mm = 150;  // distance in front of the face surface
  double palm_width_mm = 85, palm_height_mm = 100;
  Eigen::Vector3d colour_bgr{90, 120, 175};
  // Path of the palm centre in the rig-centre frame (x right, y down, mm, in the occluder's plane):
  // from `path_from_mm` at first_frame to `path_to_mm` at last_frame (default: left to right).
  Eigen::Vector2d path_from_mm{-150, 25}, path_to_mm{150, 25};
};

// Light that drifts over the take (automatic exposure or a cloud): every channel is scaled by
// gain(t) = 1 + gain_amplitude * sin(2 pi t / period_s + phase_rad), and blended towards the
// colour cast by w(t) = (1 - cos(2 pi t / period_s)) / 2: channel k x (1 + w (cast_bgr[k] - 1)).
struct LightDriftOptions {
  double gain_amplitude = 0;  // 0.4 = +-40 % brightness
  double period_s = 4;
  double phase_rad = 0;
  Eigen::Vector3d cast_bgr{1, 1, 1};  // channel gains at full cast (e.g. {0.9, 1, 1.1}: warmer)
  bool enabled() const { return gain_amplitude != 0 || cast_bgr != Eigen::Vector3d(1, 1, 1); }
  // Per-channel BGR multiplier at time t_s.
  Eigen::Vector3d GainAt(double t_s) const;
};

struct SyntheticOptions {
  VirtualRigOptions rig;
  double face_distance_mm = 650;  // from the rig centre to the front of the face at rest
  double marker_diameter_mm = 7;
  int marker_supersample = 8;                 // s x s coverage samples per pixel for marker discs (2..16)
  double min_facing_cos = 0.1;                // a disc whose normal is further from the view ray is hidden
  double visible_fraction_threshold = 0.999;  // truth "visible": this much of the disc is unoccluded
  Eigen::Vector3d skin_bgr{110, 145, 205};    // skin reflectance, 0..255
  double skin_texture = 0.05;                 // relative albedo variation (pores/freckles), deterministic
  Eigen::Vector3d background_bgr{55, 60, 62};
  Eigen::Vector3d light_direction_in_centre{-0.35, -0.45, -0.82};  // towards the light, rig-centre frame
  double ambient = 0.35, diffuse = 0.7;                            // Lambert: ambient + diffuse * max(0, n.l)
  double blur_sigma_px = 0.6;                                      // optical blur (Gaussian), 0 = none
  double noise_sigma = 2.0;         // additive Gaussian sensor noise, grey levels, 0 = none
  double motion_blur_exposure = 0;  // exposure as a fraction of the frame interval (0 = none): the
                                    // image is smeared along the head's image motion over
                                    // [t - e/2, t + e/2] (centred, so a blurred centroid stays at t)
  LightDriftOptions light_drift;
  double rate_hz = 30;  // frame i is at time i / rate_hz
  uint64_t seed = 1;
  bool draw_markers = true;  // false renders the bare face (tests, marker-free plates)
  OccluderOptions occluder;
  void Check() const;  // throws facecap::Error naming the bad option
};

// Per-frame input from the caller: the deformed face (mesh frame, mm; empty = rest shape) and an
// opaque vector passed through to the truth (muscle contractions from the face module).
struct Deformation {
  std::vector<Eigen::Vector3f> positions_mm;
  std::vector<double> contractions;
};
using DeformationFn = std::function<Deformation(int64_t frame, double time_s)>;
// Rigid motion of the head in its own (mesh) frame, about the mesh origin: the head's pose is
// left_from_mesh = left_from_rest * motion. Identity = facing the rig at face_distance_mm.
using HeadMotionFn = std::function<Rigid3d(int64_t frame, double time_s)>;

// The default motion: slow yaw +-12 deg, pitch +-6 deg, roll +-4 deg and +-10/6/15 mm sway.
Rigid3d DefaultHeadMotion(int64_t frame, double time_s);

// Fast head turns: yaw +-yaw_amplitude_rad whose peak angular speed is peak_speed_rad_s, with a
// pitch and roll of a quarter and an eighth of it at other rates, plus +-15 mm sway. Throws
// facecap::Error for a non-positive amplitude or speed.
HeadMotionFn TurningHeadMotion(double yaw_amplitude_rad, double peak_speed_rad_s);

// Moves each marker's position_mm by up to max_offset_mm (uniform in a disc in the mesh's XY
// plane, deterministic in seed) and clears its vertex (to be snapped again): stickers placed by
// hand, off the layout. A marker stays nearer its own place than a neighbour's by 0.3 x their
// distance, and no two come closer than min(0.8 x their original distance, 12 mm), so neighbours
// never trade places.
void PerturbMarkerPlacement(std::vector<MarkerSpec>* markers, double max_offset_mm, uint64_t seed);

// What one camera sees of one marker.
struct MarkerView {
  Eigen::Vector2d pixel = Eigen::Vector2d::Zero();  // disc centre, distorted pixels (as detected)
  bool in_image = false;                            // projects inside the image
  bool facing = false;                              // normal towards the camera (cos > min_facing_cos)
  double visible_fraction = 0;                      // unoccluded share of the disc's covered area (0 when not facing)
  bool visible = false;                             // facing, in image and visible_fraction >= threshold
};

struct MarkerTruth {
  std::string name;
  int vertex = -1;
  Eigen::Vector3d position_mm = Eigen::Vector3d::Zero();  // disc centre, left camera frame
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();      // left camera frame
  MarkerView left, right;
};

struct SyntheticTruth {
  int64_t frame = 0;
  double time_s = 0;
  Rigid3d left_from_mesh;  // head pose
  std::vector<MarkerTruth> markers;
  std::vector<double> contractions;  // as given by the deformation callback
  bool occluder_present = false;
};
nlohmann::json SyntheticTruthToJson(const SyntheticTruth& truth);
// Throws facecap::Error naming `where` and the field for malformed truth.
SyntheticTruth SyntheticTruthFromJson(const nlohmann::json& j, const std::string& where);

struct SyntheticFrame {
  StereoFrame frame;
  SyntheticTruth truth;
};

class SyntheticSubject {
 public:
  // `mesh` is the face at rest (mesh frame); markers are snapped to it if their vertex is unset.
  // Throws facecap::Error for invalid options, an empty mesh or a marker vertex out of range.
  SyntheticSubject(Mesh mesh, std::vector<MarkerSpec> markers, SyntheticOptions options = {},
                   HeadMotionFn head_motion = DefaultHeadMotion, DeformationFn deformation = {});
  ~SyntheticSubject();

  // Renders frame `index` (time index / rate_hz). Throws facecap::Error when the deformation
  // callback returns the wrong number of vertices.
  SyntheticFrame Render(int64_t index) const;

  const StereoRig& rig() const { return rig_.rig; }
  const Rigid3d& left_from_centre() const { return rig_.left_from_centre; }
  const Rigid3d& left_from_rest() const { return left_from_rest_; }
  const SyntheticOptions& options() const { return options_; }
  const Mesh& mesh() const { return mesh_; }
  const std::vector<MarkerSpec>& markers() const { return markers_; }
  // The settings as JSON, for take.json "extra".
  nlohmann::json Describe() const;

 private:
  struct Impl;
  Mesh mesh_;
  std::vector<MarkerSpec> markers_;
  SyntheticOptions options_;
  HeadMotionFn head_motion_;
  DeformationFn deformation_;
  VirtualRig rig_;
  Rigid3d left_from_rest_;
  std::unique_ptr<Impl> impl_;
};

}  // namespace facecap
