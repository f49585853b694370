// `facecap synth`: writes a synthetic take of the virtual subject (the project's ground truth)
// with per-frame truth files, and optionally synthetic calibration views of a planar target.
// The face moves rigidly (DefaultHeadMotion) and, when the default face and its landmarks are
// present, performs a known muscle performance through the face module's geometric model.
#include <chrono>
#include <cmath>
#include <filesystem>
#include <iostream>
#include <memory>
#include <random>

#include "app/command.h"
#include "facecap/capture/calibration_views.h"
#include "facecap/capture/marker_layout.h"
#include "facecap/capture/synthetic_subject.h"
#include "facecap/capture/take_writer.h"
#include "facecap/capture/test_head_mesh.h"
#include "facecap/core/assets.h"
#include "facecap/core/error.h"
#include "facecap/core/mesh_io.h"
#include "facecap/face/default_rig.h"
#include "facecap/face/face_model.h"
#include "facecap/face/landmarks.h"

namespace facecap::app {
namespace {

namespace fs = std::filesystem;

const char* kUsage =
    "facecap synth --out DIR [options]\n"
    "  Writes a synthetic stereo take (take format: take.json, timestamps.csv, left/, right/, truth/).\n"
    "  --out DIR            output take folder (must not hold a take already)\n"
    "  --frames N           frames to render (default 60)\n"
    "  --seed S             noise / texture / performance seed (default 1)\n"
    "  --occlude            a hand passes in front of the face (frames N/4 .. N/2)\n"
    "  --markers default|FILE  marker layout (default: assets/markers/default_12.json)\n"
    "  --mesh FILE          face mesh (default: assets/faces/default_face.obj)\n"
    "  --rigid              rigid head motion only (no muscle performance)\n"
    "  --noise SIGMA        sensor noise, grey levels (default 2)\n"
    "  --blur SIGMA         optical blur, pixels (default 0.6)\n"
    "  --calib-views K      also write K calibration views to DIR/calibration/\n"
    "  --pattern SPEC       calibration target: chessboard:9x6:25 (default), acircles:4x11:20, circles30\n";

std::string Asset(const std::string& rel) { return AssetPath(rel); }

// A smooth, known muscle performance: each DOF follows its own raised cosine within 60 % of its
// range, frequencies 0.2..0.6 Hz, phases from the seed.
struct Performance {
  std::shared_ptr<face::FaceModel> model;
  std::vector<double> freq_hz, phase_rad;
  std::vector<double> Dofs(double t) const {
    std::vector<double> dofs(model->DofCount(), 0.0);
    for (int k = 0; k < model->DofCount(); ++k) {
      const double s = 0.5 - 0.5 * std::cos(2 * M_PI * freq_hz[k] * t + phase_rad[k]);
      const double lo = model->DofMin(k), hi = model->DofMax(k);
      const double rest = std::clamp(0.0, lo, hi);
      dofs[k] = rest + 0.6 * s * ((hi > rest ? hi : lo) - rest);
    }
    return dofs;
  }
};

int Run(const std::vector<std::string>& argv) {
  Args args(argv, {"out", "frames", "seed", "markers", "mesh", "noise", "blur", "calib-views", "pattern"},
            {"occlude", "rigid"});
  const std::string out = args.Require("out");
  const int frames = args.GetInt("frames", 60, 1, 1000000);
  if (frames < 1) throw Error("--frames must be >= 1");
  const int seed = args.GetInt("seed", 1, 0);
  if (seed < 0) throw Error("--seed must be >= 0");
  // Every option is checked before the first frame is rendered: a bad one costs nothing.
  const int calib_views = args.Has("calib-views") ? args.GetInt("calib-views", 0, 1, 1000) : 0;
  const PlanarTarget target = ParseTargetSpec(args.Get("pattern", "chessboard:9x6:25"));

  // The face: the project's default face, else the generated test head.
  Mesh mesh;
  std::string mesh_name;
  const std::string mesh_path = args.Get("mesh", Asset("faces/default_face.obj"));
  const bool default_mesh = !args.Has("mesh");
  if (fs::exists(mesh_path)) {
    mesh = LoadMesh(mesh_path, {MeshUnits::kMillimetres});
    mesh_name = mesh_path;
  } else if (default_mesh) {
    mesh = MakeTestHead();
    mesh_name = "procedural test head (assets/faces/default_face.obj not found)";
  } else {
    throw Error("--mesh " + mesh_path + ": no such file");
  }

  // Markers.
  std::vector<MarkerSpec> markers;
  const std::string markers_arg = args.Get("markers", "default");
  if (markers_arg == "default") {
    const std::string layout = Asset("markers/default_12.json");
    markers = fs::exists(layout) && default_mesh && mesh_name == mesh_path ? LoadMarkerLayout(layout)
                                                                           : DefaultMarkerLayoutFor(mesh);
  } else {
    markers = LoadMarkerLayout(markers_arg);
  }
  const double snap_mm = SnapMarkersToMesh(mesh, &markers);

  // The performance: muscles when the default face's landmarks are there, else rigid only.
  Performance performance;
  std::string performance_kind = "rigid head motion only";
  const std::string landmarks_path = Asset("faces/default_face_landmarks.json");
  if (!args.Has("rigid") && default_mesh && mesh_name == mesh_path && fs::exists(landmarks_path)) {
    const face::FaceLandmarks landmarks = face::LoadLandmarks(landmarks_path);
    performance.model = std::make_shared<face::FaceModel>(mesh, face::MakeDefaultRig(mesh, landmarks));
    std::mt19937_64 rng(static_cast<uint64_t>(seed) * 31 + 7);
    std::uniform_real_distribution<double> f(0.2, 0.6), p(0, 2 * M_PI);
    for (int k = 0; k < performance.model->DofCount(); ++k) {
      performance.freq_hz.push_back(f(rng));
      performance.phase_rad.push_back(p(rng));
    }
    performance_kind =
        "rigid head motion + geometric muscle performance (" + std::to_string(performance.model->DofCount()) + " DOFs)";
  }
  DeformationFn deformation;
  if (performance.model) {
    deformation = [performance](int64_t, double t) {
      Deformation d;
      d.contractions = performance.Dofs(t);
      performance.model->DeformGeometric(d.contractions, &d.positions_mm);
      return d;
    };
  }

  SyntheticOptions options;
  options.seed = static_cast<uint64_t>(seed);
  options.noise_sigma = args.GetDouble("noise", options.noise_sigma, 0.0, 255.0);
  options.blur_sigma_px = args.GetDouble("blur", options.blur_sigma_px, 0.0, 100.0);
  if (args.Has("occlude")) {
    options.occluder.enabled = true;
    options.occluder.first_frame = frames / 4;
    options.occluder.last_frame = std::max<int64_t>(frames / 4 + 1, frames / 2);
  }
  const SyntheticSubject subject(mesh, markers, options, DefaultHeadMotion, deformation);

  TakeMetadata meta;
  meta.source_kind = SourceKind::kSynthetic;
  meta.source_description =
      "facecap synth: " + mesh_name + ", " + std::to_string(markers.size()) + " markers, " + performance_kind;
  meta.width_px = subject.rig().left.width_px;
  meta.height_px = subject.rig().left.height_px;
  meta.rate_hz = options.rate_hz;
  meta.rig = subject.rig();
  meta.extra = subject.Describe();
  meta.extra["performance"] = performance_kind;
  meta.extra["marker_snap_max_mm"] = snap_mm;
  if (performance.model) {
    nlohmann::json names = nlohmann::json::array();
    for (int k = 0; k < performance.model->DofCount(); ++k) names.push_back(performance.model->DofName(k));
    meta.extra["contraction_names"] = names;
  }
  TakeWriterOptions writer_options{out};
  writer_options.block_when_full = true;
  TakeWriter writer(writer_options, meta);
  writer.Open();
  const auto t0 = std::chrono::steady_clock::now();
  for (int i = 0; i < frames; ++i) {
    const SyntheticFrame f = subject.Render(i);
    writer.Push(f.frame, SyntheticTruthToJson(f.truth));
  }
  const TakeWriterStats stats = writer.Close();
  if (stats.failed) throw Error(out + ": " + stats.error);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::cout << "wrote " << stats.frames_written << " frames to " << out << " (" << performance_kind << ", "
            << markers.size() << " markers, " << seconds << " s)\n";

  if (calib_views > 0) {
    CalibrationViewOptions cv_options;
    cv_options.views = calib_views;
    cv_options.seed = static_cast<uint64_t>(seed);
    cv_options.render.noise_sigma = options.noise_sigma;
    cv_options.render.blur_sigma_px = options.blur_sigma_px;
    cv_options.render.noise_seed = static_cast<uint64_t>(seed) + 1;
    VirtualRig vr{subject.rig(), subject.left_from_centre()};
    const std::vector<CalibrationView> rendered =
        RenderCalibrationViews(target, vr.rig, vr.left_from_centre, cv_options);
    TakeMetadata cmeta = meta;
    cmeta.source_description = "facecap synth: calibration views of " + target.spec;
    cmeta.rate_hz = 1;
    cmeta.extra = {{"generator", "facecap synthetic calibration views"},
                   {"target", target.spec},
                   {"seed", seed},
                   {"views", calib_views}};
    TakeWriterOptions calib_options{out + "/calibration"};
    calib_options.block_when_full = true;
    TakeWriter cwriter(calib_options, cmeta);
    cwriter.Open();
    for (const CalibrationView& v : rendered) cwriter.Push(v.frame, CalibrationViewTruthToJson(target, v));
    const TakeWriterStats cstats = cwriter.Close();
    if (cstats.failed) throw Error(out + "/calibration: " + cstats.error);
    std::cout << "wrote " << cstats.frames_written << " calibration views of " << target.spec << " to " << out
              << "/calibration\n";
  }
  return 0;
}

FACECAP_COMMAND({"synth", "render a synthetic stereo take with ground truth", kUsage, Run});

}  // namespace
}  // namespace facecap::app
