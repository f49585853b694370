// `facecap perform`: a tracked marker file -> muscle IK -> the animated face as glTF (issue 7).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>

#include "app/command.h"
#include "facecap/core/error.h"
#include "facecap/core/json_file.h"
#include "facecap/core/mesh_io.h"
#include "facecap/io/contraction_csv.h"
#include "facecap/io/gltf_export.h"
#include "facecap/io/marker_csv.h"
#include "facecap/perform/face_loading.h"
#include "facecap/perform/keyframe_plan.h"
#include "facecap/perform/layout_on_mesh.h"
#include "facecap/perform/performance_pipeline.h"
#include "facecap/perform/setup_file.h"

namespace facecap::app {
namespace {

using namespace facecap::perform;

const char* kUsage =
    "facecap perform --markers MARKERS.csv [--setup S | --mesh M --rig R --correspondences FILE|auto]\n"
    "                [--solver jt|dls] [--mode geometric|physical] --out ANIM.glb [--curves CURVES.csv]\n"
    "                [--kernel biharmonic|triharmonic|thin_plate|gaussian|multiquadric]\n"
    "                [--max-keyframes N] [--save-setup S] [--use-carried] [--corrective none|surface] [--json]\n"
    "  Drives the muscle face from tracked markers (paper sec. 6): the neutral markers are mapped onto\n"
    "  their mesh vertices by an RBF, each frame's marker divergences become IK targets, the muscle IK\n"
    "  solves the contractions and the jaw, and the deformed face is written as an animated glTF 2.0\n"
    "  binary (Blender: File > Import > glTF 2.0, then play).\n"
    "  --markers FILE       the tracker's CSV (facecap track): head-frame positions and divergences\n"
    "  --setup FILE         a setup file (mesh, rig, correspondences, RBF, IK options, neutral)\n"
    "  --mesh, --rig        a face mesh and its muscle rig JSON (default: the default face and rig;\n"
    "                       a mesh without --rig gets the default rig carried onto it)\n"
    "  --correspondences    a correspondences JSON ({\"markers\":[{\"name\",\"vertex\"}]}) or 'auto'\n"
    "                       (default: auto, from the marker layout)\n"
    "  --layout FILE        the marker layout the tracker used (facecap track --layout), for auto\n"
    "                       (default: the setup's, else default-12)\n"
    "  --solver jt|dls      the paper's Jacobian transpose (Algorithm 2) or bounded damped least\n"
    "                       squares (default)\n"
    "  --mode               geometric (default) or physical (the tissue simulation)\n"
    "  --curves FILE        also write the contraction curves (CSV, one column per muscle and the jaw)\n"
    "  --max-keyframes N    at most N glTF keyframes, evenly spaced (0: every frame; default: every frame up\n"
    "                       to 300, longer takes 300 keys, so memory stays bounded)\n"
    "  --save-setup FILE    write the setup used (correspondences, RBF, options) for reuse\n"
    "  --use-carried        also use markers the tracker carried (stale positions); default: tracked only\n"
    "  --corrective KIND    after the IK: surface (default: what the muscles miss at the markers spread\n"
    "                       over the surface, so the face passes through them) or none (pure muscles)\n"
    "  --json               print a JSON summary instead of text\n";

// The marker file as frames of head-frame positions, and the neutral recovered from it.
struct MarkerTake {
  std::vector<std::string> labels;
  std::vector<int64_t> frame_numbers;
  std::vector<double> times_s;
  std::vector<std::vector<std::optional<Eigen::Vector3d>>> in_head;  // frames x labels
  std::vector<Eigen::Vector3d> neutral_in_head;                       // NaN when never known
};

MarkerTake ReadTake(const std::string& path, bool use_carried) {
  const std::vector<MarkerCsvRow> rows = ReadMarkerCsv(path);
  if (rows.empty()) throw Error(path + ": no marker rows");
  MarkerTake take;
  std::map<std::string, int> label_index;
  std::map<int64_t, int> frame_index;
  for (const auto& r : rows) {
    if (!label_index.count(r.marker)) {
      label_index[r.marker] = static_cast<int>(take.labels.size());
      take.labels.push_back(r.marker);
    }
    if (!frame_index.count(r.frame)) {
      frame_index[r.frame] = 0;
    }
  }
  int k = 0;
  for (auto& [frame, index] : frame_index) {
    index = k++;
    take.frame_numbers.push_back(frame);
  }
  const size_t nl = take.labels.size();
  take.times_s.assign(frame_index.size(), 0.0);
  take.in_head.assign(frame_index.size(), std::vector<std::optional<Eigen::Vector3d>>(nl));
  std::vector<Eigen::Vector3d> sum(nl, Eigen::Vector3d::Zero());
  std::vector<int> count(nl, 0);
  for (const auto& r : rows) {
    const int f = frame_index[r.frame], m = label_index[r.marker];
    take.times_s[f] = r.time_s;
    // Neutral from every row that has it; IK targets only from tracked markers (a carried marker
    // holds a stale position; with --use-carried it is used as well).
    if (r.status == "tracked" || (use_carried && r.status == "carried")) take.in_head[f][m] = r.point_in_head_mm;
    if (r.point_in_head_mm && r.divergence_mm) {
      sum[m] += *r.point_in_head_mm - *r.divergence_mm;  // neutral = position - divergence
      ++count[m];
    }
  }
  for (size_t f = 1; f < take.times_s.size(); ++f)
    if (!(take.times_s[f] > take.times_s[f - 1]))
      throw Error(path + ": frame " + std::to_string(take.frame_numbers[f]) + " does not come later than the one before");
  take.neutral_in_head.assign(nl, Eigen::Vector3d::Constant(std::nan("")));
  for (size_t m = 0; m < nl; ++m) {
    if (count[m] > 0) {
      take.neutral_in_head[m] = sum[m] / count[m];
      continue;
    }
    for (const auto& frame : take.in_head)  // no divergences: the first head-frame position
      if (frame[m]) {
        take.neutral_in_head[m] = *frame[m];
        break;
      }
  }
  return take;
}

// Reorders correspondences (by name) onto the take's labels.
Correspondences ForLabels(const Correspondences& given, const std::vector<std::string>& labels, const std::string& where) {
  Correspondences out(labels);
  for (int i = 0; i < given.marker_count(); ++i) {
    const auto v = given.VertexOf(i);
    if (!v) continue;
    const auto it = std::find(labels.begin(), labels.end(), given.marker_names()[i]);
    if (it != labels.end()) out.Set(static_cast<int>(it - labels.begin()), *v);
  }
  if (out.AssignedCount() == 0)
    throw Error(where + ": no marker of the correspondences is in the marker file (names differ?)");
  return out;
}

double Median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

int Run(const std::vector<std::string>& argv) {
  Args args(argv, {"markers", "setup", "mesh", "rig", "correspondences", "solver", "mode", "out", "curves",
                   "kernel", "max-keyframes", "save-setup", "layout", "corrective"},
            {"json", "use-carried"});
  const std::string markers_path = args.Require("markers");
  const std::string out_path = args.Require("out");
  if (args.Has("setup") && (args.Has("mesh") || args.Has("rig") || args.Has("correspondences")))
    throw Error("--setup already names the mesh, rig and correspondences; do not combine it with --mesh/--rig/--correspondences");

  SetupFile setup;
  std::string setup_path;
  if (args.Has("setup")) {
    setup_path = args.Get("setup");
    setup = LoadSetup(setup_path);
  }
  const std::string mesh_path =
      args.Has("setup") ? ResolveSetupPath(setup_path, setup.mesh_path) : args.Get("mesh");
  const std::string rig_path =
      args.Has("setup") ? ResolveSetupPath(setup_path, setup.muscle_rig_path) : args.Get("rig");
  if (args.Has("solver")) {
    const auto s = ParseIkSolver(args.Get("solver"));
    if (!s) throw Error("--solver must be jt or dls, got '" + args.Get("solver") + "'");
    setup.ik.solver = *s;
  }
  if (args.Has("mode")) {
    const auto m = ParseDeformMode(args.Get("mode"));
    if (!m) throw Error("--mode must be geometric or physical, got '" + args.Get("mode") + "'");
    setup.mode = *m;
  }
  if (args.Has("kernel")) {
    const auto k = ParseRbfKernel(args.Get("kernel"));
    if (!k) throw Error("--kernel: unknown kernel '" + args.Get("kernel") + "'");
    setup.rbf_options.kernel = *k;
    setup.rbf.reset();  // refit with the kernel asked for
  }
  if (args.Has("corrective")) {
    const auto c = ParseCorrectiveKind(args.Get("corrective"));
    if (!c) throw Error("--corrective must be none or surface, got '" + args.Get("corrective") + "'");
    setup.corrective.kind = *c;
  }
  const int max_keys_asked = args.GetInt("max-keyframes", -1, 0);  // -1: not given

  const MarkerTake take = ReadTake(markers_path, args.Has("use-carried"));
  std::unique_ptr<face::FaceModel> face_model;
  if (args.Has("setup") && rig_path.empty() && !setup.muscle_rig.is_null()) {
    Mesh mesh = mesh_path.empty() ? LoadMesh(DefaultFaceMeshPath(), {MeshUnits::kMillimetres}) : LoadMesh(mesh_path);
    face_model = std::make_unique<face::FaceModel>(
        std::move(mesh), face::MuscleRigFromJsonText(setup.muscle_rig.dump(), setup_path + ": muscle_rig"));
  } else {
    face_model = LoadFaceModel(mesh_path, rig_path);
  }
  const Mesh& mesh = face_model->rest();

  // Neutral: the setup's when it has one for these markers, else the marker file's.
  std::vector<Eigen::Vector3d> neutral = take.neutral_in_head;
  if (!setup.neutral_in_head_mm.empty() && setup.correspondences.marker_count() ==
                                               static_cast<int>(setup.neutral_in_head_mm.size())) {
    for (int i = 0; i < setup.correspondences.marker_count(); ++i) {
      const auto it = std::find(take.labels.begin(), take.labels.end(), setup.correspondences.marker_names()[i]);
      if (it != take.labels.end() && setup.neutral_in_head_mm[i].allFinite())
        neutral[it - take.labels.begin()] = setup.neutral_in_head_mm[i];
    }
  }

  // Correspondences: the setup's, a file, or auto-suggested from the default layout.
  Correspondences corr;
  std::string corr_source;
  const std::string corr_arg = args.Get("correspondences", "auto");
  if (args.Has("setup") && setup.correspondences.AssignedCount() > 0) {
    corr = ForLabels(setup.correspondences, take.labels, setup_path);
    corr_source = "setup";
  } else if (corr_arg != "auto") {
    const nlohmann::json j = ReadJsonFile(corr_arg, "correspondences file");
    corr = ForLabels(Correspondences::FromJson(j.contains("correspondences") ? j["correspondences"] : j, corr_arg),
                     take.labels, corr_arg);
    corr_source = corr_arg;
    setup.rbf.reset();
  } else {
    const MarkerLayout layout = args.Has("layout") ? LoadTrackingLayout(args.Get("layout"))
                                : setup.marker_layout.is_null()
                                    ? LoadDefaultTrackingLayout()
                                    : MarkerLayoutFromJson(setup.marker_layout, setup_path + ": marker_layout");
    if (args.Has("layout")) setup.marker_layout = MarkerLayoutToJson(layout);  // kept by --save-setup
    const Mesh default_face = LoadMesh(DefaultFaceMeshPath(), {MeshUnits::kMillimetres});
    corr = SuggestFromLayout(layout, take.labels, neutral, mesh, default_face, mesh_path.empty()).correspondences;
    corr_source = "auto";
    setup.rbf.reset();
  }
  corr.CheckAgainstMesh(mesh.VertexCount(), "correspondences");

  RbfFitSummary rbf_summary;
  Rbf3d rbf = setup.rbf && setup.rbf->IsFitted() ? *setup.rbf
                                                 : FitMarkerToMeshRbf(neutral, corr, mesh.positions_mm,
                                                                      setup.rbf_options, &rbf_summary);

  PipelineOptions options;
  options.ik = setup.ik;
  options.physical = setup.mode == DeformMode::kPhysical;
  options.corrective = setup.corrective;
  PerformancePipeline pipeline(*face_model, corr, rbf, neutral, options);

  io::MeshAnimation anim;
  anim.name = "facecap_face";
  anim.rest_positions_mm = mesh.positions_mm;
  anim.triangles = mesh.triangles;
  io::ContractionCurves curves;
  curves.dof_names = pipeline.ik_model().DofNames();
  std::vector<double> rms, ik_ms, map_ms, deform_ms, iterations;
  double worst_rms = 0;
  // Only the keyframes' meshes are kept (bounded memory on long takes: keyframe_plan.h).
  const int frame_count = static_cast<int>(take.in_head.size());
  const int max_keys = max_keys_asked >= 0 ? max_keys_asked : frame_count > kDefaultMaxKeyframes ? kDefaultMaxKeyframes : 0;
  if (max_keys_asked < 0 && max_keys > 0)
    std::fprintf(stderr, "note: %d frames: the glb keeps %d evenly spaced keyframes (--max-keyframes N to choose, "
                 "0 for every frame)\n", frame_count, max_keys);
  const std::vector<int> keys = EvenlySpacedKeyframes(frame_count, max_keys);
  size_t next_key = 0;
  for (size_t f = 0; f < take.in_head.size(); ++f) {
    PerformedFrame out = pipeline.Process(take.in_head[f], take.frame_numbers[f], take.times_s[f]);
    if (next_key < keys.size() && keys[next_key] == static_cast<int>(f)) {
      anim.times_s.push_back(take.times_s[f]);
      anim.frames_mm.push_back(std::move(out.positions_mm));
      ++next_key;
    }
    curves.times_s.push_back(take.times_s[f]);
    curves.values.push_back(ToStdVector(out.dofs));
    if (out.markers_used > 0) {
      rms.push_back(out.ik.rms_residual_mm);
      worst_rms = std::max(worst_rms, out.ik.rms_residual_mm);
    }
    iterations.push_back(out.ik.iterations);
    map_ms.push_back(out.timings.map_ms);
    ik_ms.push_back(out.timings.ik_ms);
    deform_ms.push_back(out.timings.deform_ms);
  }
  io::GltfExportOptions gopt;
  gopt.max_keyframes = 0;  // the keys were chosen above
  const io::GltfExportReport report = io::ExportAnimatedGlb(anim, out_path, gopt);
  if (args.Has("curves")) io::WriteContractionCsv(curves, args.Get("curves"));
  if (args.Has("save-setup")) {
    setup.correspondences = corr;
    setup.neutral_in_head_mm = neutral;
    setup.rbf = rbf;
    if (setup.mesh_path.empty()) setup.mesh_path = mesh_path;
    if (setup.muscle_rig_path.empty() && setup.muscle_rig.is_null())
      setup.muscle_rig = nlohmann::json::parse(face::MuscleRigToJsonText(face_model->rig()));
    SaveSetup(setup, args.Get("save-setup"));
  }

  double mean_iters = 0;
  for (double i : iterations) mean_iters += i / iterations.size();
  if (args.Has("json")) {
    nlohmann::json j;
    j["frames"] = take.in_head.size();
    j["markers"] = take.labels.size();
    j["markers_paired"] = corr.AssignedCount();
    j["correspondences"] = corr_source;
    j["solver"] = IkSolverName(options.ik.solver);
    j["mode"] = DeformModeName(setup.mode);
    j["rbf_kernel"] = RbfKernelName(rbf.options().kernel);
    j["ik_residual_mm"] = {{"median", Median(rms)}, {"max", worst_rms}};
    j["ik_iterations_mean"] = mean_iters;
    j["stage_ms"] = {{"map", Median(map_ms)}, {"ik", Median(ik_ms)}, {"deform", Median(deform_ms)}};
    j["out"] = out_path;
    j["keyframes"] = report.keyframes;
    j["bytes"] = report.bytes;
    if (args.Has("curves")) j["curves"] = args.Get("curves");
    std::printf("%s\n", j.dump(2).c_str());
  } else {
    std::printf("%zu frames, %zu markers (%d paired, correspondences: %s), solver %s, %s mode\n",
                take.in_head.size(), take.labels.size(), corr.AssignedCount(), corr_source.c_str(),
                IkSolverName(options.ik.solver), DeformModeName(setup.mode));
    std::printf("IK residual: median %.3f mm, worst %.3f mm RMS; %.1f iterations per frame\n", Median(rms),
                worst_rms, mean_iters);
    std::printf("median per frame: map %.3f ms, IK %.3f ms, deform %.3f ms\n", Median(map_ms), Median(ik_ms),
                Median(deform_ms));
    std::printf("wrote %s: %d keyframes, %d vertices, %.1f MB\n", out_path.c_str(), report.keyframes,
                report.vertices, report.bytes / 1e6);
    if (args.Has("curves")) std::printf("wrote %s\n", args.Get("curves").c_str());
  }
  return 0;
}

FACECAP_COMMAND({"perform", "drive the muscle face from tracked markers; export glTF + curves", kUsage, Run});

}  // namespace
}  // namespace facecap::app
