#include "facecap/capture/synthetic_subject.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <opencv2/imgproc.hpp>

#include "facecap/capture/rig_json.h"
#include "facecap/core/error.h"
#include "mesh_rasterizer.h"
#include "undistort_map.h"

namespace facecap {

using capture_internal::RasterBuffers;
using capture_internal::UndistortMap;
using nlohmann::json;

namespace {

uint64_t SplitMix64(uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

// Value noise in [-1, 1] on a lattice of `cell_mm`, trilinear, keyed by seed.
float ValueNoise(const Eigen::Vector3f& p, float cell_mm, uint64_t seed) {
  const Eigen::Vector3f q = p / cell_mm;
  const float fx = std::floor(q.x()), fy = std::floor(q.y()), fz = std::floor(q.z());
  const float tx = q.x() - fx, ty = q.y() - fy, tz = q.z() - fz;
  auto corner = [&](int dx, int dy, int dz) {
    const uint64_t h =
        SplitMix64(seed ^ SplitMix64(static_cast<uint64_t>(static_cast<int64_t>(fx) + dx) * 73856093ull ^
                                     static_cast<uint64_t>(static_cast<int64_t>(fy) + dy) * 19349663ull ^
                                     static_cast<uint64_t>(static_cast<int64_t>(fz) + dz) * 83492791ull));
    return static_cast<float>(h >> 40) / static_cast<float>(1ull << 24) * 2.f - 1.f;
  };
  auto lerp = [](float a, float b, float t) { return a + (b - a) * t; };
  const float c00 = lerp(corner(0, 0, 0), corner(1, 0, 0), tx), c10 = lerp(corner(0, 1, 0), corner(1, 1, 0), tx);
  const float c01 = lerp(corner(0, 0, 1), corner(1, 0, 1), tx), c11 = lerp(corner(0, 1, 1), corner(1, 1, 1), tx);
  return lerp(lerp(c00, c10, ty), lerp(c01, c11, ty), tz);
}

Eigen::Matrix3d RotY(double a) { return Eigen::AngleAxisd(a, Eigen::Vector3d::UnitY()).toRotationMatrix(); }

json Vec(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }

Eigen::Vector3d VecFrom(const json& j, const char* key, const std::string& where) {
  if (!j.contains(key) || !j[key].is_array() || j[key].size() != 3) {
    throw Error(where + ": field '" + key + "' must be 3 numbers");
  }
  Eigen::Vector3d v;
  for (int i = 0; i < 3; ++i) {
    if (!j[key][i].is_number()) throw Error(where + ": field '" + key + "' must be 3 numbers");
    v[i] = j[key][i].get<double>();
  }
  return v;
}

json ViewToJson(const MarkerView& v) {
  return {{"pixel", {v.pixel.x(), v.pixel.y()}},
          {"in_image", v.in_image},
          {"facing", v.facing},
          {"visible_fraction", v.visible_fraction},
          {"visible", v.visible}};
}

MarkerView ViewFromJson(const json& j, const std::string& where) {
  MarkerView v;
  if (!j.is_object()) throw Error(where + " must be an object");
  if (!j.contains("pixel") || !j["pixel"].is_array() || j["pixel"].size() != 2) {
    throw Error(where + ": field 'pixel' must be 2 numbers");
  }
  v.pixel = {j["pixel"][0].get<double>(), j["pixel"][1].get<double>()};
  for (const char* key : {"in_image", "facing", "visible"}) {
    if (!j.contains(key) || !j[key].is_boolean()) throw Error(where + ": field '" + key + "' must be true/false");
  }
  v.in_image = j["in_image"];
  v.facing = j["facing"];
  v.visible = j["visible"];
  if (!j.contains("visible_fraction") || !j["visible_fraction"].is_number()) {
    throw Error(where + ": field 'visible_fraction' must be a number");
  }
  v.visible_fraction = j["visible_fraction"];
  return v;
}

}  // namespace

void VirtualRigOptions::Check() const {
  if (width_px < 16 || height_px < 16) throw Error("VirtualRigOptions: image must be at least 16x16");
  if (!(focal_px > 0)) throw Error("VirtualRigOptions: focal_px must be > 0");
  if (!(baseline_mm > 0)) throw Error("VirtualRigOptions: baseline_mm must be > 0");
  if (!(std::abs(vergence_rad) < 1.0)) throw Error("VirtualRigOptions: |vergence_rad| must be < 1");
}

VirtualRig MakeVirtualRig(const VirtualRigOptions& o) {
  o.Check();
  VirtualRig out;
  CameraIntrinsics& l = out.rig.left;
  l.width_px = o.width_px;
  l.height_px = o.height_px;
  l.fx_px = o.focal_px;
  l.fy_px = o.focal_px * 1.001;
  l.cx_px = (o.width_px - 1) / 2.0 + 2.3;
  l.cy_px = (o.height_px - 1) / 2.0 - 1.7;
  l.dist = o.dist;
  CameraIntrinsics& r = out.rig.right;
  r = l;
  r.fx_px = o.focal_px * 1.006;
  r.fy_px = o.focal_px * 1.0065;
  r.cx_px = (o.width_px - 1) / 2.0 - 3.1;
  r.cy_px = (o.height_px - 1) / 2.0 + 1.2;
  r.dist[0] = o.dist[0] * 0.93;
  r.dist[1] = o.dist[1] * 1.05;
  // Cameras at x = -+baseline/2 in the centre frame, each turned inwards about y by vergence/2.
  const Rigid3d centre_from_left{RotY(o.vergence_rad / 2), Eigen::Vector3d(-o.baseline_mm / 2, 0, 0)};
  const Rigid3d centre_from_right{RotY(-o.vergence_rad / 2), Eigen::Vector3d(o.baseline_mm / 2, 0, 0)};
  out.left_from_centre = centre_from_left.Inverse();
  out.rig.right_from_left = centre_from_right.Inverse() * centre_from_left;
  return out;
}

Rigid3d DefaultHeadMotion(int64_t /*frame*/, double t) {
  const double deg = M_PI / 180;
  Rigid3d m;
  m.R = RotationFromEulerXyz(6 * deg * std::sin(2 * M_PI * 0.37 * t + 1.0), 12 * deg * std::sin(2 * M_PI * 0.25 * t),
                             4 * deg * std::sin(2 * M_PI * 0.19 * t + 0.5));
  m.t_mm = {10 * std::sin(2 * M_PI * 0.21 * t), 6 * std::sin(2 * M_PI * 0.29 * t + 2.0),
            15 * std::sin(2 * M_PI * 0.17 * t + 0.7)};
  return m;
}

Eigen::Vector3d LightDriftOptions::GainAt(double t_s) const {
  const double gain = 1 + gain_amplitude * std::sin(2 * M_PI * t_s / period_s + phase_rad);
  const double w = 0.5 * (1 - std::cos(2 * M_PI * t_s / period_s));
  return gain * (Eigen::Vector3d::Ones() + w * (cast_bgr - Eigen::Vector3d::Ones()));
}

HeadMotionFn TurningHeadMotion(double yaw_amplitude_rad, double peak_speed_rad_s) {
  if (!(yaw_amplitude_rad > 0) || !(peak_speed_rad_s > 0))
    throw Error("TurningHeadMotion: amplitude and peak speed must be positive");
  const double omega = peak_speed_rad_s / yaw_amplitude_rad;  // yaw = A sin(omega t): peak A omega
  return [yaw_amplitude_rad, omega](int64_t, double t) {
    Rigid3d m;
    m.R = RotationFromEulerXyz(0.25 * yaw_amplitude_rad * std::sin(0.61 * omega * t + 0.4),
                               yaw_amplitude_rad * std::sin(omega * t),
                               0.125 * yaw_amplitude_rad * std::sin(0.43 * omega * t + 1.1));
    m.t_mm = {12 * std::sin(0.37 * omega * t), 6 * std::sin(0.29 * omega * t + 2.0),
              15 * std::sin(0.23 * omega * t + 0.7)};
    return m;
  };
}

void PerturbMarkerPlacement(std::vector<MarkerSpec>* markers, double max_offset_mm, uint64_t seed) {
  if (!markers) throw Error("PerturbMarkerPlacement: no markers");
  if (!(max_offset_mm >= 0)) throw Error("PerturbMarkerPlacement: max_offset_mm must be >= 0");
  const std::vector<MarkerSpec> original = *markers;
  uint64_t state = SplitMix64(seed * 0x51ED27u + 3);
  auto uniform = [&] {
    state = SplitMix64(state);
    return static_cast<double>(state >> 11) / static_cast<double>(1ull << 53);
  };
  for (size_t i = 0; i < markers->size(); ++i) {
    MarkerSpec& m = (*markers)[i];
    for (int attempt = 0; attempt < 64; ++attempt) {
      const double r = max_offset_mm * std::sqrt(uniform()), a = 2 * M_PI * uniform();
      const Eigen::Vector3d p = original[i].position_mm + Eigen::Vector3d(r * std::cos(a), r * std::sin(a), 0);
      bool ok = true;
      for (size_t k = 0; k < original.size() && ok; ++k) {
        if (k == i) continue;
        const double d0 = (original[i].position_mm - original[k].position_mm).norm();
        // Not towards a neighbour's place (a hand does not put the upper lip's sticker below the lower's) ...
        ok = (p - original[k].position_mm).norm() - (p - original[i].position_mm).norm() >= 0.3 * d0;
        // ... and not onto a sticker already moved.
        if (ok && k < i) ok = (p - (*markers)[k].position_mm).norm() >= std::min(0.8 * d0, 12.0);
      }
      if (ok || attempt == 63) {
        if (ok) m.position_mm = p;
        break;
      }
    }
    m.vertex = -1;
  }
}

void SyntheticOptions::Check() const {
  rig.Check();
  if (!(face_distance_mm > 50)) throw Error("SyntheticOptions: face_distance_mm must be > 50");
  if (!(marker_diameter_mm > 0)) throw Error("SyntheticOptions: marker_diameter_mm must be > 0");
  if (marker_supersample < 2 || marker_supersample > 16) {
    throw Error("SyntheticOptions: marker_supersample must be 2..16");
  }
  if (!(blur_sigma_px >= 0) || !(noise_sigma >= 0)) {
    throw Error("SyntheticOptions: blur_sigma_px and noise_sigma must be >= 0");
  }
  if (!(rate_hz > 0)) throw Error("SyntheticOptions: rate_hz must be > 0");
  if (!(light_direction_in_centre.norm() > 0)) throw Error("SyntheticOptions: light direction is zero");
  if (!(motion_blur_exposure >= 0 && motion_blur_exposure <= 1)) {
    throw Error("SyntheticOptions: motion_blur_exposure must be in [0, 1]");
  }
  if (!(light_drift.period_s > 0) || !(std::abs(light_drift.gain_amplitude) < 1) ||
      !(light_drift.cast_bgr.minCoeff() > 0)) {
    throw Error("SyntheticOptions: light_drift needs period_s > 0, |gain_amplitude| < 1 and a positive cast");
  }
  if (occluder.enabled && occluder.last_frame <= occluder.first_frame) {
    throw Error("SyntheticOptions: occluder.last_frame must be after occluder.first_frame");
  }
}

struct SyntheticSubject::Impl {
  UndistortMap left_map, right_map;
  Impl(const StereoRig& rig) : left_map(rig.left), right_map(rig.right) {}
};

SyntheticSubject::SyntheticSubject(Mesh mesh, std::vector<MarkerSpec> markers, SyntheticOptions options,
                                   HeadMotionFn head_motion, DeformationFn deformation)
    : mesh_(std::move(mesh)),
      markers_(std::move(markers)),
      options_(std::move(options)),
      head_motion_(std::move(head_motion)),
      deformation_(std::move(deformation)) {
  options_.Check();
  if (mesh_.positions_mm.empty() || mesh_.triangles.empty()) {
    throw Error("SyntheticSubject: the face mesh is empty");
  }
  for (const MarkerSpec& m : markers_) {
    if (m.vertex >= mesh_.VertexCount()) {
      throw Error("SyntheticSubject: marker '" + m.name + "' sits on vertex " + std::to_string(m.vertex) +
                  " but the mesh has " + std::to_string(mesh_.VertexCount()));
    }
  }
  bool unsnapped = false;
  for (const MarkerSpec& m : markers_) unsnapped |= m.vertex < 0;
  if (unsnapped) SnapMarkersToMesh(mesh_, &markers_);
  rig_ = MakeVirtualRig(options_.rig);
  // Rest pose: the face's front (max z) at face_distance_mm on the rig's axis, facing the rig
  // (mesh +Y up -> camera -y, mesh +Z out of the face -> camera -z).
  const Bounds b = ComputeBounds(mesh_.positions_mm);
  Rigid3d centre_from_rest;
  centre_from_rest.R = Eigen::Vector3d(1, -1, -1).asDiagonal();
  centre_from_rest.t_mm = {-b.Centre().x(), b.Centre().y(), options_.face_distance_mm + b.max.z()};
  left_from_rest_ = rig_.left_from_centre * centre_from_rest;
  impl_ = std::make_unique<Impl>(rig_.rig);
}

SyntheticSubject::~SyntheticSubject() = default;

json SyntheticSubject::Describe() const {
  const SyntheticOptions& o = options_;
  return {{"generator", "facecap synthetic subject"},
          {"seed", o.seed},
          {"rate_hz", o.rate_hz},
          {"face_distance_mm", o.face_distance_mm},
          {"baseline_mm", o.rig.baseline_mm},
          {"vergence_rad", o.rig.vergence_rad},
          {"marker_diameter_mm", o.marker_diameter_mm},
          {"marker_supersample", o.marker_supersample},
          {"blur_sigma_px", o.blur_sigma_px},
          {"noise_sigma", o.noise_sigma},
          {"occluder", o.occluder.enabled},
          {"motion_blur_exposure", o.motion_blur_exposure},
          {"light_gain_amplitude", o.light_drift.gain_amplitude},
          {"mesh_vertices", mesh_.VertexCount()},
          {"mesh_triangles", mesh_.TriangleCount()},
          {"markers", [&] {
             json a = json::array();
             for (const MarkerSpec& m : markers_) a.push_back({{"name", m.name}, {"vertex", m.vertex}});
             return a;
           }()}};
}

SyntheticFrame SyntheticSubject::Render(int64_t index) const {
  const SyntheticOptions& o = options_;
  const double time_s = static_cast<double>(index) / o.rate_hz;
  SyntheticFrame out;
  SyntheticTruth& truth = out.truth;
  truth.frame = index;
  truth.time_s = time_s;

  // Deformed shape (mesh frame) and head pose.
  Deformation deformation;
  if (deformation_) deformation = deformation_(index, time_s);
  const std::vector<Eigen::Vector3f>& shape =
      deformation.positions_mm.empty() ? mesh_.positions_mm : deformation.positions_mm;
  if (shape.size() != mesh_.positions_mm.size()) {
    throw Error("SyntheticSubject: the deformation for frame " + std::to_string(index) + " has " +
                std::to_string(shape.size()) + " vertices, the mesh " + std::to_string(mesh_.positions_mm.size()));
  }
  truth.contractions = deformation.contractions;
  std::vector<Eigen::Vector3f> normals;
  ComputeVertexNormals(shape, mesh_.triangles, &normals);
  truth.left_from_mesh = left_from_rest_ * (head_motion_ ? head_motion_(index, time_s) : Rigid3d{});

  // Occluder plane in the centre frame, in front of the face, moving along +x.
  const OccluderOptions& occ = o.occluder;
  const bool occluder_on = occ.enabled && index >= occ.first_frame && index <= occ.last_frame;
  truth.occluder_present = occluder_on;
  const double occ_fraction =
      occluder_on ? static_cast<double>(index - occ.first_frame) / static_cast<double>(occ.last_frame - occ.first_frame)
                  : 0.0;
  const Eigen::Vector2d occ_centre = occ.path_from_mm + occ_fraction * (occ.path_to_mm - occ.path_from_mm);
  const double occ_z = o.face_distance_mm - occ.in_front_of_face_mm;
  // Hand outline in its plane (x right, y down): palm ellipse, four fingers, a thumb.
  auto inside_hand = [&](double x, double y) {
    const double ax = occ.palm_width_mm / 2, ay = occ.palm_height_mm / 2;
    if ((x * x) / (ax * ax) + (y * y) / (ay * ay) <= 1) return true;
    auto capsule = [](double px, double py, double x0, double y0, double x1, double y1, double r) {
      const double dx = x1 - x0, dy = y1 - y0;
      const double t = std::clamp(((px - x0) * dx + (py - y0) * dy) / (dx * dx + dy * dy), 0.0, 1.0);
      const double ex = px - (x0 + t * dx), ey = py - (y0 + t * dy);
      return ex * ex + ey * ey <= r * r;
    };
    const double fingers[4][2] = {{-30, 75}, {-10, 88}, {10, 84}, {30, 68}};  // x, length
    for (const auto& f : fingers)
      if (capsule(x, y, f[0], -ay * 0.7, f[0] * 1.15, -ay * 0.7 - f[1], 9)) return true;
    return capsule(x, y, ax * 0.7, 0, ax * 0.7 + 45, -35, 11);
  };

  const double r_mm = o.marker_diameter_mm / 2;
  const double depth_tolerance_mm = 2.5;  // disc plane vs faceted surface under it
  const Eigen::Vector3d light_centre = o.light_direction_in_centre.normalized();

  for (int cam = 0; cam < 2; ++cam) {
    const CameraIntrinsics& intr = cam == 0 ? rig_.rig.left : rig_.rig.right;
    const UndistortMap& map = cam == 0 ? impl_->left_map : impl_->right_map;
    const Rigid3d cam_from_left = cam == 0 ? Rigid3d{} : rig_.rig.right_from_left;
    const Rigid3d cam_from_mesh = cam_from_left * truth.left_from_mesh;
    const Rigid3d cam_from_centre = cam_from_left * rig_.left_from_centre;
    const Eigen::Vector3d light = (cam_from_centre.R * light_centre).normalized();
    const Eigen::Vector3f light_f = light.cast<float>();

    std::vector<Eigen::Vector3f> p_cam(shape.size()), n_cam(shape.size());
    const Eigen::Matrix3f Rf = cam_from_mesh.R.cast<float>();
    const Eigen::Vector3f tf = cam_from_mesh.t_mm.cast<float>();
    for (size_t i = 0; i < shape.size(); ++i) {
      p_cam[i] = Rf * shape[i] + tf;
      n_cam[i] = Rf * normals[i];
    }
    RasterBuffers buffers;
    // Background: a soft vertical gradient so the image is not flat.
    buffers.Reset(intr.width_px, intr.height_px, o.background_bgr);
    for (int y = 0; y < intr.height_px; ++y) {
      const float g = 0.85f + 0.3f * static_cast<float>(y) / static_cast<float>(intr.height_px);
      cv::Vec3f* row = buffers.colour.ptr<cv::Vec3f>(y);
      for (int x = 0; x < intr.width_px; ++x) row[x] *= g;
    }
    const Eigen::Vector3f skin = o.skin_bgr.cast<float>();
    const float tex = static_cast<float>(o.skin_texture);
    const uint64_t tex_seed = SplitMix64(o.seed * 7919 + 17);
    const float ambient = static_cast<float>(o.ambient), diffuse = static_cast<float>(o.diffuse);
    capture_internal::RasterizeMesh(
        intr, p_cam, n_cam, shape, mesh_.triangles,
        [&](const Eigen::Vector3f&, const Eigen::Vector3f& n, const Eigen::Vector3f& pm) {
          const float variation = 0.65f * ValueNoise(pm, 2.5f, tex_seed) + 0.35f * ValueNoise(pm, 9.f, tex_seed + 1);
          const float shade = ambient + diffuse * std::max(0.f, n.dot(light_f));
          return Eigen::Vector3f(skin * (1.f + tex * variation) * shade);
        },
        &buffers);

    // The hand: ray-cast the plane through every pixel of its bounding box.
    if (occluder_on) {
      const Rigid3d centre_from_cam = cam_from_centre.Inverse();
      const Eigen::Vector3d o_c = centre_from_cam.t_mm;
      int x0 = intr.width_px, x1 = -1, y0 = intr.height_px, y1 = -1;
      for (double sx : {-1.0, 1.0})
        for (double sy : {-1.0, 1.0}) {
          const Eigen::Vector3d corner(occ_centre.x() + sx * 140, occ_centre.y() + sy * 160, occ_z);
          const auto q = intr.Project(cam_from_centre * corner);
          if (!q) continue;
          x0 = std::min(x0, static_cast<int>(q->x()) - 2);
          x1 = std::max(x1, static_cast<int>(q->x()) + 2);
          y0 = std::min(y0, static_cast<int>(q->y()) - 2);
          y1 = std::max(y1, static_cast<int>(q->y()) + 2);
        }
      x0 = std::max(x0, 0), y0 = std::max(y0, 0);
      x1 = std::min(x1, intr.width_px - 1), y1 = std::min(y1, intr.height_px - 1);
      const Eigen::Vector3f hand = occ.colour_bgr.cast<float>();
      const Eigen::Vector3f hand_normal = (cam_from_centre.R * Eigen::Vector3d(0, 0, -1)).cast<float>();
      const float hand_shade = ambient + diffuse * std::max(0.f, hand_normal.dot(light_f));
      for (int y = y0; y <= y1; ++y)
        for (int x = x0; x <= x1; ++x) {
          const Eigen::Vector2d n = map.Approx(x, y);
          const Eigen::Vector3d dir_cam(n.x(), n.y(), 1.0);
          const Eigen::Vector3d d = centre_from_cam.R * dir_cam;
          if (std::abs(d.z()) < 1e-9) continue;
          const double t = (occ_z - o_c.z()) / d.z();  // camera depth of the hit (dir_cam.z = 1)
          if (t <= 0) continue;
          const Eigen::Vector3d hit = o_c + t * d;
          if (!inside_hand(hit.x() - occ_centre.x(), hit.y() - occ_centre.y())) continue;
          float& depth = buffers.depth.at<float>(y, x);
          if (!(t < depth)) continue;
          depth = static_cast<float>(t);
          const Eigen::Vector3f pm = hit.cast<float>();
          const float variation = ValueNoise(pm, 4.f, tex_seed + 5);
          const Eigen::Vector3f c = hand * (1.f + 0.04f * variation) * hand_shade;
          buffers.colour.at<cv::Vec3f>(y, x) = cv::Vec3f(c.x(), c.y(), c.z());
        }
    }

    // Marker discs: exact coverage by s x s ray casts per pixel against the disc (tangent plane at
    // the vertex), each sample depth-tested against the z-buffer, blended by visible coverage.
    if (cam == 0) truth.markers.resize(markers_.size());
    const int s = o.marker_supersample;
    for (size_t k = 0; k < markers_.size(); ++k) {
      const MarkerSpec& spec = markers_[k];
      MarkerTruth& mt = truth.markers[k];
      const Eigen::Vector3d c_left = truth.left_from_mesh * shape[spec.vertex].cast<double>();
      const Eigen::Vector3d n_left = (truth.left_from_mesh.R * normals[spec.vertex].cast<double>()).normalized();
      if (cam == 0) {
        mt.name = spec.name;
        mt.vertex = spec.vertex;
        mt.position_mm = c_left;
        mt.normal = n_left;
      }
      MarkerView& view = cam == 0 ? mt.left : mt.right;
      const Eigen::Vector3d c = cam_from_left * c_left;
      const Eigen::Vector3d n = cam_from_left.R * n_left;
      const auto centre_px = intr.Project(c);
      if (!centre_px) continue;
      view.pixel = *centre_px;
      view.in_image = view.pixel.x() >= -0.5 && view.pixel.y() >= -0.5 && view.pixel.x() <= intr.width_px - 0.5 &&
                      view.pixel.y() <= intr.height_px - 0.5;
      view.facing = n.dot(-c) / c.norm() > o.min_facing_cos;
      if (!view.facing) continue;
      // Bounding box from the projected rim.
      const Eigen::Vector3d e1 = n.unitOrthogonal(), e2 = n.cross(e1);
      double bx0 = 1e9, bx1 = -1e9, by0 = 1e9, by1 = -1e9;
      bool rim_ok = true;
      for (int i = 0; i < 24; ++i) {
        const double a = 2 * M_PI * i / 24;
        const auto q = intr.Project(c + r_mm * (std::cos(a) * e1 + std::sin(a) * e2));
        if (!q) {
          rim_ok = false;
          break;
        }
        bx0 = std::min(bx0, q->x()), bx1 = std::max(bx1, q->x());
        by0 = std::min(by0, q->y()), by1 = std::max(by1, q->y());
      }
      if (!rim_ok) continue;
      const int px0 = std::max(0, static_cast<int>(std::floor(bx0)) - 1);
      const int px1 = std::min(intr.width_px - 1, static_cast<int>(std::ceil(bx1)) + 1);
      const int py0 = std::max(0, static_cast<int>(std::floor(by0)) - 1);
      const int py1 = std::min(intr.height_px - 1, static_cast<int>(std::ceil(by1)) + 1);
      const Eigen::Vector3d marker_colour = spec.colour_bgr * (o.ambient + o.diffuse * std::max(0.0, n.dot(light)));
      const double nc = n.dot(c);
      int64_t covered = 0, visible = 0;
      for (int y = py0; y <= py1; ++y)
        for (int x = px0; x <= px1; ++x) {
          const float zbuf = buffers.depth.at<float>(y, x);
          int pix_visible = 0;
          for (int j = 0; j < s; ++j)
            for (int i = 0; i < s; ++i) {
              const double u = x - 0.5 + (i + 0.5) / s, v = y - 0.5 + (j + 0.5) / s;
              const Eigen::Vector2d ray = map.Exact(u, v);
              const Eigen::Vector3d dir(ray.x(), ray.y(), 1.0);
              const double denom = n.dot(dir);
              if (std::abs(denom) < 1e-12) continue;
              const double t = nc / denom;
              if (t <= 0) continue;
              if ((t * dir - c).squaredNorm() > r_mm * r_mm) continue;
              ++covered;
              if (t <= zbuf + depth_tolerance_mm) ++pix_visible;
            }
          if (pix_visible == 0) continue;
          visible += pix_visible;
          if (!o.draw_markers) continue;  // coverage and truth only
          const float alpha = static_cast<float>(pix_visible) / static_cast<float>(s * s);
          cv::Vec3f& px = buffers.colour.at<cv::Vec3f>(y, x);
          for (int ch = 0; ch < 3; ++ch) px[ch] = (1 - alpha) * px[ch] + alpha * static_cast<float>(marker_colour[ch]);
        }
      view.visible_fraction = covered > 0 ? static_cast<double>(visible) / static_cast<double>(covered) : 0.0;
      view.visible = view.in_image && view.visible_fraction >= o.visible_fraction_threshold;
    }

    // Lens blur, sensor noise, 8-bit quantisation.
    cv::Mat image = buffers.colour;
    if (o.motion_blur_exposure > 0 && head_motion_) {
      // Motion blur: a line kernel along the image motion of the face's front (the markers'
      // centroid) over the exposure, centred on the frame time.
      Eigen::Vector3d front = Eigen::Vector3d::Zero();
      for (const MarkerSpec& spec : markers_) front += shape[spec.vertex].cast<double>();
      if (!markers_.empty()) front /= static_cast<double>(markers_.size());
      const double half_s = 0.5 * o.motion_blur_exposure / o.rate_hz;
      auto pixel_at = [&](double t) {
        const Rigid3d left_from_mesh = left_from_rest_ * head_motion_(index, t);
        return intr.Project(cam_from_left * (left_from_mesh * front));
      };
      const auto a = pixel_at(time_s - half_s), b = pixel_at(time_s + half_s);
      if (a && b && (*b - *a).norm() > 0.5) {
        const Eigen::Vector2d d = *b - *a;
        const int half = static_cast<int>(std::ceil(0.5 * d.norm())) + 1;
        cv::Mat kernel = cv::Mat::zeros(2 * half + 1, 2 * half + 1, CV_32F);
        const int steps = 8 * (2 * half + 1);
        for (int i = 0; i <= steps; ++i) {  // the segment, sampled and splatted bilinearly
          const Eigen::Vector2d q = Eigen::Vector2d(half, half) + (static_cast<double>(i) / steps - 0.5) * d;
          const int x0 = static_cast<int>(std::floor(q.x())), y0 = static_cast<int>(std::floor(q.y()));
          const float fx = static_cast<float>(q.x() - x0), fy = static_cast<float>(q.y() - y0);
          kernel.at<float>(y0, x0) += (1 - fx) * (1 - fy);
          if (x0 + 1 <= 2 * half) kernel.at<float>(y0, x0 + 1) += fx * (1 - fy);
          if (y0 + 1 <= 2 * half) kernel.at<float>(y0 + 1, x0) += (1 - fx) * fy;
          if (x0 + 1 <= 2 * half && y0 + 1 <= 2 * half) kernel.at<float>(y0 + 1, x0 + 1) += fx * fy;
        }
        kernel /= cv::sum(kernel)[0];
        cv::filter2D(image, image, -1, kernel, cv::Point(-1, -1), 0, cv::BORDER_REPLICATE);
      }
    }
    if (o.blur_sigma_px > 0) cv::GaussianBlur(image, image, cv::Size(0, 0), o.blur_sigma_px);
    if (o.light_drift.enabled()) {
      const Eigen::Vector3d g = o.light_drift.GainAt(time_s);
      cv::multiply(image, cv::Scalar(g[0], g[1], g[2]), image);
    }
    if (o.noise_sigma > 0) {
      cv::Mat noise(image.size(), CV_32FC3);
      cv::RNG rng(SplitMix64(o.seed ^ SplitMix64(static_cast<uint64_t>(index) * 2 + cam)));
      rng.fill(noise, cv::RNG::NORMAL, 0.0, o.noise_sigma);
      image += noise;
    }
    cv::Mat bgr8;
    image.convertTo(bgr8, CV_8UC3);
    (cam == 0 ? out.frame.left : out.frame.right) = bgr8;
  }
  out.frame.index = index;
  out.frame.left_time_s = out.frame.right_time_s = time_s;
  return out;
}

json SyntheticTruthToJson(const SyntheticTruth& t) {
  json markers = json::array();
  for (const MarkerTruth& m : t.markers) {
    markers.push_back({{"name", m.name},
                       {"vertex", m.vertex},
                       {"position_mm", Vec(m.position_mm)},
                       {"normal", Vec(m.normal)},
                       {"left", ViewToJson(m.left)},
                       {"right", ViewToJson(m.right)}});
  }
  return {{"frame", t.frame},
          {"time_s", t.time_s},
          {"left_from_mesh", RigidToJson(t.left_from_mesh)},
          {"markers", markers},
          {"contractions", t.contractions},
          {"occluder_present", t.occluder_present}};
}

SyntheticTruth SyntheticTruthFromJson(const json& j, const std::string& where) {
  if (!j.is_object()) throw Error(where + ": truth must be a JSON object");
  SyntheticTruth t;
  if (!j.contains("frame") || !j["frame"].is_number_integer())
    throw Error(where + ": field 'frame' must be an integer");
  t.frame = j["frame"];
  if (!j.contains("time_s") || !j["time_s"].is_number()) throw Error(where + ": field 'time_s' must be a number");
  t.time_s = j["time_s"];
  if (!j.contains("left_from_mesh")) throw Error(where + ": field 'left_from_mesh' is missing");
  t.left_from_mesh = RigidFromJson(j["left_from_mesh"], where + ": left_from_mesh");
  if (!j.contains("markers") || !j["markers"].is_array()) throw Error(where + ": field 'markers' must be an array");
  for (size_t i = 0; i < j["markers"].size(); ++i) {
    const json& m = j["markers"][i];
    const std::string w = where + ": markers[" + std::to_string(i) + "]";
    if (!m.is_object() || !m.contains("name") || !m["name"].is_string())
      throw Error(w + ": field 'name' must be a string");
    MarkerTruth mt;
    mt.name = m["name"];
    mt.vertex = m.value("vertex", -1);
    mt.position_mm = VecFrom(m, "position_mm", w);
    mt.normal = VecFrom(m, "normal", w);
    if (!m.contains("left") || !m.contains("right")) throw Error(w + ": fields 'left' and 'right' are required");
    mt.left = ViewFromJson(m["left"], w + ".left");
    mt.right = ViewFromJson(m["right"], w + ".right");
    t.markers.push_back(mt);
  }
  if (j.contains("contractions")) {
    if (!j["contractions"].is_array()) throw Error(where + ": field 'contractions' must be an array");
    for (const json& c : j["contractions"]) {
      if (!c.is_number()) throw Error(where + ": field 'contractions' must hold numbers");
      t.contractions.push_back(c);
    }
  }
  t.occluder_present = j.value("occluder_present", false);
  return t;
}

}  // namespace facecap
