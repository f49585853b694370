#include "facecap/tracking/hard_takes.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <optional>

#include "facecap/capture/marker_layout.h"
#include "facecap/capture/test_head_mesh.h"
#include "facecap/core/assets.h"
#include "facecap/core/error.h"
#include "facecap/core/mesh_io.h"

namespace facecap {
namespace {

// Deterministic uniform numbers in [0, 1) from (seed, stream).
double Uniform(uint64_t seed, uint64_t stream) {
  uint64_t x = seed * 0x9E3779B97F4A7C15ull + stream * 0xD1B54A32D192ED03ull + 0x632BE59BD9B4E019ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  x ^= x >> 31;
  return static_cast<double>(x >> 11) / static_cast<double>(1ull << 53);
}
double Between(uint64_t seed, uint64_t stream, double lo, double hi) { return lo + (hi - lo) * Uniform(seed, stream); }

double Bump(double phase) {  // 0 .. 1 .. 0 and rest: a smooth, half-time-active pulse
  const double s = std::max(0.0, std::sin(phase));
  return s * s;
}

}  // namespace

const char* HardTakeKindName(HardTakeKind kind) {
  switch (kind) {
    case HardTakeKind::kClean: return "clean";
    case HardTakeKind::kHand: return "hand";
    case HardTakeKind::kFastLightNoiseHand: return "fast-light-noise-hand";
    case HardTakeKind::kLight: return "light";
  }
  return "?";
}

DeformationFn ProceduralExpressions(const Mesh& rest, const std::vector<MarkerSpec>& markers, double speed) {
  auto at = [&](const char* name) -> std::optional<Eigen::Vector3f> {
    for (const MarkerSpec& m : markers)
      if (m.name == name) {
        if (m.vertex >= 0 && m.vertex < rest.VertexCount()) return rest.positions_mm[m.vertex];
        return m.position_mm.cast<float>();
      }
    return std::nullopt;
  };
  struct Handle {
    Eigen::Vector3f centre, direction;  // direction: displacement at full strength, mm
    float sigma_mm;
    int channel;  // 0 brows, 1 smile
  };
  std::vector<Handle> handles;
  for (const char* b : {"brow_l", "brow_r"})
    if (auto c = at(b)) handles.push_back({*c, Eigen::Vector3f(0, 4.f, 0.5f), 14.f, 0});
  for (const char* m : {"mouth_l", "mouth_r"})
    if (auto c = at(m)) handles.push_back({*c, Eigen::Vector3f(c->x() > 0 ? 4.f : -4.f, 4.f, -1.5f), 10.f, 1});
  const auto upper = at("upper_lip"), lower = at("lower_lip");
  const bool jaw = upper && lower;
  const float slit_y = jaw ? 0.5f * (upper->y() + lower->y()) : 0.f;
  const Eigen::Vector3f hinge = jaw ? Eigen::Vector3f(0, slit_y + 42.f, upper->z() - 94.f) : Eigen::Vector3f::Zero();
  return [rest, handles, jaw, slit_y, hinge, speed](int64_t, double t) {
    const double w = 2 * M_PI * speed;
    const float strength[2] = {static_cast<float>(Bump(w * 0.31 * t - 0.6)),
                               static_cast<float>(Bump(w * 0.23 * t + 1.3))};
    const float jaw_rad = static_cast<float>(0.2 * Bump(w * 0.19 * t - 2.1));
    Deformation d;
    d.contractions = {strength[0], strength[1], jaw_rad};
    d.positions_mm = rest.positions_mm;
    for (Eigen::Vector3f& p : d.positions_mm) {
      const Eigen::Vector3f p0 = p;
      for (const Handle& h : handles) {
        if (strength[h.channel] <= 0) continue;
        const float r2 = (p0 - h.centre).squaredNorm();
        if (r2 > 9 * h.sigma_mm * h.sigma_mm) continue;
        p += strength[h.channel] * std::exp(-0.5f * r2 / (h.sigma_mm * h.sigma_mm)) * h.direction;
      }
      if (jaw && jaw_rad > 0) {
        const float u = std::clamp((slit_y - p0.y()) / 4.0f, 0.0f, 1.0f);  // below the mouth's slit
        if (u > 0) {
          const Eigen::AngleAxisf turn(u * jaw_rad, Eigen::Vector3f::UnitX());  // chin down and back
          p = hinge + turn * (p - hinge);
        }
      }
    }
    return d;
  };
}

HardTake MakeHardTake(HardTakeKind kind, uint64_t seed, int frames) {
  if (frames < 2) throw Error("hard take: need at least 2 frames");
  HardTake take;
  take.frames = frames;
  take.layout = LoadDefaultTrackingLayout();
  std::vector<MarkerSpec> specs = LoadMarkerLayout(AssetPath("markers/default_12.json"));
  char what[400];
  // Head shape and size: the default face scaled, or (every third seed, or without the asset) the
  // procedural head with other proportions.
  Mesh mesh;
  const std::string face = AssetPath("faces/default_face.obj");
  const bool procedural = seed % 3 == 0 || !std::filesystem::exists(face);
  double scale = 1;
  if (procedural) {
    TestHeadOptions h;
    h.half_width_mm = Between(seed, 1, 64, 80);
    h.half_height_mm = Between(seed, 2, 90, 108);
    h.half_depth_mm = Between(seed, 3, 82, 96);
    h.nose_height_mm = Between(seed, 4, 16, 26);
    mesh = MakeTestHead(h);
    // The layout is written for the default face (front at z ~ 100): move it onto this head's front.
    for (MarkerSpec& m : specs) m.position_mm.z() += h.half_depth_mm - 100;
    std::snprintf(what, sizeof what, "procedural head %.0fx%.0fx%.0f mm, nose %.0f mm", 2 * h.half_width_mm,
                  2 * h.half_height_mm, 2 * h.half_depth_mm, h.nose_height_mm);
  } else {
    mesh = LoadMesh(face, {MeshUnits::kMillimetres});
    scale = Between(seed, 5, 0.88, 1.12);
    for (Eigen::Vector3f& p : mesh.positions_mm) p *= static_cast<float>(scale);
    for (MarkerSpec& m : specs) m.position_mm *= scale;
    std::snprintf(what, sizeof what, "default face x%.3f", scale);
  }
  take.description = what;
  // Stickers up to 10 mm off the layout, on skin the cameras see (a hand does not stick one in the
  // eye socket or the mouth's crease): the placement with the fewest markers facing away or under
  // an overhang, those few put back where the layout says.
  {
    const std::vector<MarkerSpec> nominal = specs;
    const std::vector<Eigen::Vector3f> normals = ComputeVertexNormals(mesh);
    auto open_to_camera = [&](int v) {
      const Eigen::Vector3f& p = mesh.positions_mm[v];
      if (normals[v].z() < 0.55f) return false;
      // Skin in front of it (an eyelid, a lip), not the surface around it: within 3 mm of its line of
      // sight along +Z, higher, and over 6 mm away.
      for (const Eigen::Vector3f& q : mesh.positions_mm)
        if (q.z() > p.z() + 1.5f && (q.head<2>() - p.head<2>()).squaredNorm() < 9.f && (q - p).squaredNorm() > 36.f)
          return false;
      return true;
    };
    std::vector<MarkerSpec> best;
    int best_bad = 1 << 30;
    for (int attempt = 0; attempt < 8 && best_bad > 0; ++attempt) {
      std::vector<MarkerSpec> trial = nominal;
      PerturbMarkerPlacement(&trial, 10.0, seed + 7919ull * attempt);
      SnapMarkersToMesh(mesh, &trial);
      int bad = 0;
      for (MarkerSpec& m : trial) bad += !open_to_camera(m.vertex);
      if (bad < best_bad) best_bad = bad, best = trial;
    }
    for (size_t i = 0; i < best.size(); ++i)
      if (!open_to_camera(best[i].vertex)) {
        best[i] = nominal[i];
        std::vector<MarkerSpec> one = {best[i]};
        SnapMarkersToMesh(mesh, &one);
        best[i] = one[0];
      }
    specs = best;
  }

  SyntheticOptions o;
  o.seed = seed;
  o.face_distance_mm = Between(seed, 6, 600, 700);
  o.skin_bgr = Eigen::Vector3d(Between(seed, 7, 80, 130), Between(seed, 8, 110, 160), Between(seed, 9, 160, 215));
  HeadMotionFn motion = TurningHeadMotion(14 * M_PI / 180, Between(seed, 10, 0.35, 0.6));
  if (kind == HardTakeKind::kHand || kind == HardTakeKind::kFastLightNoiseHand) {
    o.occluder.enabled = true;
    const int duration = kind == HardTakeKind::kHand && seed == 1 ? 15 : static_cast<int>(Between(seed, 11, 5, 30.99));
    o.occluder.first_frame = static_cast<int64_t>(Between(seed, 12, 40, std::max(41, frames - duration - 10)));
    o.occluder.last_frame = o.occluder.first_frame + duration - 1;
    o.occluder.in_front_of_face_mm = Between(seed, 13, 40, 150);
    o.occluder.colour_bgr = o.skin_bgr * Between(seed, 14, 0.85, 1.0);
    // Across a random point of the face (rig-centre frame at the face's depth), in a random direction.
    const double depth_ratio = (o.face_distance_mm - o.occluder.in_front_of_face_mm) / o.face_distance_mm;
    const Eigen::Vector2d target(Between(seed, 15, -50, 50), Between(seed, 16, -60, 60));
    const double angle = Between(seed, 17, 0, 2 * M_PI);
    const Eigen::Vector2d dir(std::cos(angle), std::sin(angle));
    o.occluder.path_from_mm = depth_ratio * target - 170 * dir;
    o.occluder.path_to_mm = depth_ratio * target + 170 * dir;
    char hand[200];
    std::snprintf(hand, sizeof hand, "; hand frames %lld-%lld, %.0f mm in front, across (%.0f, %.0f) at %.0f deg",
                  static_cast<long long>(o.occluder.first_frame), static_cast<long long>(o.occluder.last_frame),
                  o.occluder.in_front_of_face_mm, target.x(), target.y(), angle * 180 / M_PI);
    take.description += hand;
  }
  if (kind == HardTakeKind::kFastLightNoiseHand) {
    const double peak = Between(seed, 18, 2.0, 2.5), amplitude = Between(seed, 19, 25, 35) * M_PI / 180;
    motion = TurningHeadMotion(amplitude, peak);
    o.noise_sigma = Between(seed, 20, 4, 5);
    o.motion_blur_exposure = 0.5;
    o.light_drift.gain_amplitude = 0.4;
    o.light_drift.period_s = Between(seed, 21, 2.5, 4);
    o.light_drift.phase_rad = Between(seed, 22, 0, 2 * M_PI);
    const double cast = Between(seed, 23, -0.1, 0.1);
    o.light_drift.cast_bgr = Eigen::Vector3d(1 - cast, 1 + Between(seed, 24, -0.05, 0.05), 1 + cast);
    char fast[200];
    std::snprintf(fast, sizeof fast,
                  "; turns %.0f deg at %.2f rad/s peak, light +-40 %% cast %+.2f, noise %.1f, blur 0.5",
                  amplitude * 180 / M_PI, peak, cast, o.noise_sigma);
    take.description += fast;
  }
  if (kind == HardTakeKind::kLight) {
    motion = TurningHeadMotion(Between(seed, 30, 12, 20) * M_PI / 180, Between(seed, 31, 0.6, 1.2));
    o.noise_sigma = 3;
    o.light_drift.gain_amplitude = 0.4;
    o.light_drift.period_s = Between(seed, 32, 2, 3);
    o.light_drift.phase_rad = Between(seed, 33, 0, 2 * M_PI);
    // A cast of 10-15 % in a random direction of the chromaticity plane (blue-red and green-magenta).
    const double size = Between(seed, 34, 0.10, 0.15), angle = Between(seed, 35, 0, 2 * M_PI);
    const Eigen::Vector3d u = std::cos(angle) * Eigen::Vector3d(-1, 0, 1).normalized() +
                              std::sin(angle) * Eigen::Vector3d(-1, 2, -1).normalized();
    o.light_drift.cast_bgr = Eigen::Vector3d::Ones() + size * u;
    char light[200];
    std::snprintf(light, sizeof light, "; light +-40 %% over %.1f s, cast BGR %.2f/%.2f/%.2f, noise 3",
                  o.light_drift.period_s, o.light_drift.cast_bgr[0], o.light_drift.cast_bgr[1],
                  o.light_drift.cast_bgr[2]);
    take.description += light;
  }
  take.subject = std::make_shared<SyntheticSubject>(mesh, specs, o, motion, ProceduralExpressions(mesh, specs));
  return take;
}

}  // namespace facecap
