// `facecap perform`: a tracked marker file -> muscle IK -> the animated face as glTF (issue 7).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>

#include "app/command.h"
#include "facecap/core/error.h"
#include "facecap/core/json_file.h"
#include "facecap/core/mesh_io.h"
#include "facecap/io/arkit_csv.h"
#include "facecap/io/character_glb.h"
#include "facecap/io/contraction_csv.h"
#include "facecap/io/gltf_export.h"
#include "facecap/io/marker_csv.h"
#include "facecap/perform/arkit_channels.h"
#include "facecap/perform/character.h"
#include "facecap/perform/face_loading.h"
#include "facecap/perform/frame_latency.h"
#include "facecap/perform/head_motion.h"
#include "facecap/perform/keyframe_plan.h"
#include "facecap/perform/layout_on_mesh.h"
#include "facecap/perform/performance_pipeline.h"
#include "facecap/perform/setup_file.h"
#include "facecap/stream/osc_streamer.h"

namespace facecap::app {
namespace {

using namespace facecap::perform;

const char* kUsage =
    "facecap perform --markers MARKERS.csv [--setup S | --mesh M --rig R --correspondences FILE|auto]\n"
    "                [--solver jt|dls] [--mode geometric|physical] --out ANIM.glb [--curves CURVES.csv]\n"
    "                [--kernel biharmonic|triharmonic|thin_plate|gaussian|multiquadric]\n"
    "                [--max-keyframes N] [--save-setup S] [--use-carried] [--corrective none|surface] [--json] "
    "[--arkit-csv OUT.csv]\n"
    "                [--stream osc://HOST:PORT[?from=LOCAL_PORT]] [--stream-format vmc|facecap] [--realtime]\n"
    "                [--mesh CHARACTER.glb | --mesh NEUTRAL.obj --shapes A.obj,B.obj|FOLDER]\n"
    "  Drives the muscle face from tracked markers (paper sec. 6): the neutral markers are mapped onto\n"
    "  their mesh vertices by an RBF, each frame's marker divergences become IK targets, the muscle IK\n"
    "  solves the contractions and the jaw, and the deformed face is written as an animated glTF 2.0\n"
    "  binary (Blender: File > Import > glTF 2.0, then play).\n"
    "  --markers FILE       the tracker's CSV (facecap track): head-frame positions and divergences\n"
    "  --setup FILE         a setup file (mesh, rig, correspondences, RBF, IK options, neutral)\n"
    "  --mesh, --rig        a face mesh and its muscle rig JSON (default: the default face and rig;\n"
    "                       a mesh without --rig gets the default rig carried onto it)\n"
    "  --mesh CHARACTER.glb a character with its own named morph targets (or --mesh NEUTRAL.obj --shapes):\n"
    "                       its weights are solved every frame and written to --out with its own targets\n"
    "  --correspondences    a correspondences JSON ({\"markers\":[{\"name\",\"vertex\"}]}) or 'auto'\n"
    "                       (default: auto, from the marker layout)\n"
    "  --layout FILE        the marker layout the tracker used (facecap track --layout), for auto\n"
    "                       (default: the setup's, else default-12)\n"
    "  --solver jt|dls      the paper's Jacobian transpose (Algorithm 2) or bounded damped least\n"
    "                       squares (default)\n"
    "  --mode               geometric (default) or physical (the tissue simulation)\n"
    "  --curves FILE        also write the contraction curves (CSV: one column per muscle and the jaw, the\n"
    "                       52 ARKit channels as arkit_<name>, the head pose as head_*)\n"
    "  --arkit-csv FILE     the 52 ARKit channels and head yaw/pitch/roll in Live Link Face's CSV layout\n"
    "  --stream URL         stream every frame over OSC/UDP (one bundle per frame) to osc://HOST:PORT\n"
    "  --stream-format F    vmc (default: VSeeFace/Warudo perfect sync, ARKit names) or facecap (muscles,\n"
    "                       jaw, head, markers, frame number and capture time)\n"
    "  --realtime           replay the take at its own rate (for streaming)\n"
    "  --max-keyframes N    one morph target per key, at most N keys (default: the compact export, a\n"
    "                       deformation basis with every vertex within 0.05 mm of every frame); only the\n"
    "                       keys' meshes are kept, evenly spaced, so memory stays bounded\n"
    "  --save-setup FILE    write the setup used (correspondences, RBF, options; a character as the\n"
    "                       character) for reuse with --setup\n"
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
  // Every row's head-frame and camera-frame positions and status (head pose, streaming).
  std::vector<std::vector<std::optional<Eigen::Vector3d>>> any_in_head, in_left;
  std::vector<std::vector<std::string>> status;
  std::vector<Eigen::Vector3d> neutral_in_head;  // NaN when never known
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
  take.any_in_head = take.in_left = take.in_head;
  take.status.assign(frame_index.size(), std::vector<std::string>(nl, "lost"));
  std::vector<Eigen::Vector3d> sum(nl, Eigen::Vector3d::Zero());
  std::vector<int> count(nl, 0);
  for (const auto& r : rows) {
    const int f = frame_index[r.frame], m = label_index[r.marker];
    take.times_s[f] = r.time_s;
    take.any_in_head[f][m] = r.point_in_head_mm;
    take.in_left[f][m] = r.point_in_left_mm;
    take.status[f][m] = r.status;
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
      throw Error(path + ": frame " + std::to_string(take.frame_numbers[f]) +
                  " does not come later than the one before");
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
Correspondences ForLabels(const Correspondences& given, const std::vector<std::string>& labels,
                          const std::string& where) {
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

nlohmann::json NanToNull(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(); }

// The take's frame rate from its median frame interval (30 when it has one frame).
double FramesPerSecond(const std::vector<double>& times_s) {
  std::vector<double> dt;
  for (size_t f = 1; f < times_s.size(); ++f) dt.push_back(times_s[f] - times_s[f - 1]);
  if (dt.empty()) return 30.0;
  std::sort(dt.begin(), dt.end());
  const double d = dt[dt.size() / 2];
  return d > 0 ? std::max(1.0, std::round(1.0 / d)) : 30.0;
}

double Median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

int Run(const std::vector<std::string>& argv) {
  Args args(argv,
            {"markers", "setup", "mesh", "rig", "correspondences", "solver", "mode", "out", "curves", "kernel",
             "max-keyframes", "save-setup", "layout", "corrective", "arkit-csv", "stream", "stream-format", "shapes"},
            {"json", "use-carried", "realtime"});
  const std::string markers_path = args.Require("markers");
  const std::string out_path = args.Require("out");
  if (args.Has("setup") && (args.Has("mesh") || args.Has("rig") || args.Has("correspondences")))
    throw Error(
        "--setup already names the mesh, rig and correspondences; do not combine it with "
        "--mesh/--rig/--correspondences");

  SetupFile setup;
  std::string setup_path;
  if (args.Has("setup")) {
    setup_path = args.Get("setup");
    setup = LoadSetup(setup_path);
  }
  const std::string mesh_path = args.Has("setup") ? ResolveSetupPath(setup_path, setup.mesh_path) : args.Get("mesh");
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
  const int max_keys = args.GetInt("max-keyframes", 0, 0);  // 0: the compact export
  // Streaming: a malformed URL or format stops the run before anything is written; a host that does
  // not resolve or a local port in use is reported, and the other outputs are still written.
  std::optional<stream::OscUrl> stream_url;
  if (args.Has("stream")) stream_url = stream::ParseOscUrl(args.Get("stream"));
  const auto stream_format = stream::ParseStreamFormat(args.Get("stream-format", "vmc"));
  if (!stream_format) throw Error("--stream-format must be vmc or facecap, got '" + args.Get("stream-format") + "'");
  if (args.Has("stream-format") && !stream_url) throw Error("--stream-format needs --stream osc://HOST:PORT");

  const MarkerTake take = ReadTake(markers_path, args.Has("use-carried"));
  std::unique_ptr<face::FaceModel> face_model;
  std::optional<Character> character;                        // --mesh CHARACTER.glb: drive its own blendshapes
  std::vector<std::string> character_shapes;                 // --mesh NEUTRAL.obj --shapes ...: the shape OBJs
  if (args.Has("setup") && !setup.character_path.empty()) {  // a setup saved with a character (issue 13)
    const std::string path = ResolveSetupPath(setup_path, setup.character_path);
    std::vector<std::string> shapes;
    for (const std::string& shape : setup.character_shapes) shapes.push_back(ResolveSetupPath(setup_path, shape));
    character = io::IsCharacterGlbPath(path) ? io::LoadCharacterGlb(path) : io::LoadCharacterObjs(path, shapes);
    if (!setup.muscle_rig.is_null())
      face_model = std::make_unique<face::FaceModel>(
          character->neutral, face::MuscleRigFromJsonText(setup.muscle_rig.dump(), setup_path + ": muscle_rig"));
    else
      face_model = FaceModelOnMesh(character->neutral, rig_path);
  } else if (args.Has("setup") && rig_path.empty() && !setup.muscle_rig.is_null()) {
    Mesh mesh = mesh_path.empty() ? LoadMesh(DefaultFaceMeshPath(), {MeshUnits::kMillimetres}) : LoadMesh(mesh_path);
    face_model = std::make_unique<face::FaceModel>(
        std::move(mesh), face::MuscleRigFromJsonText(setup.muscle_rig.dump(), setup_path + ": muscle_rig"));
  } else if (!args.Has("setup") && (io::IsCharacterGlbPath(mesh_path) || args.Has("shapes"))) {
    if (!io::IsCharacterGlbPath(mesh_path)) character_shapes = io::ListShapeObjs(args.Get("shapes"));
    character = io::IsCharacterGlbPath(mesh_path) ? io::LoadCharacterGlb(mesh_path)
                                                  : io::LoadCharacterObjs(mesh_path, character_shapes);
    face_model = FaceModelOnMesh(character->neutral, rig_path);
  } else {
    face_model = LoadFaceModel(mesh_path, rig_path);
  }
  const Mesh& mesh = face_model->rest();

  // Neutral: the setup's when it has one for these markers, else the marker file's.
  std::vector<Eigen::Vector3d> neutral = take.neutral_in_head;
  if (!setup.neutral_in_head_mm.empty() &&
      setup.correspondences.marker_count() == static_cast<int>(setup.neutral_in_head_mm.size())) {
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
    corr = SuggestFromLayout(layout, take.labels, neutral, mesh, default_face, mesh_path.empty() && !character)
               .correspondences;
    corr_source = "auto";
    setup.rbf.reset();
  }
  corr.CheckAgainstMesh(mesh.VertexCount(), "correspondences");

  RbfFitSummary rbf_summary;
  Rbf3d rbf = setup.rbf && setup.rbf->IsFitted()
                  ? *setup.rbf
                  : FitMarkerToMeshRbf(neutral, corr, mesh.positions_mm, setup.rbf_options, &rbf_summary);

  PipelineOptions options;
  options.ik = setup.ik;
  options.physical = setup.mode == DeformMode::kPhysical;
  options.corrective = setup.corrective;
  // The tissue and the corrective layer need the whole mesh inside the pipeline; plain geometric
  // frames are deformed below, after the frame is streamed (lower latency).
  options.deform_full_mesh = options.physical || options.corrective.kind != CorrectiveKind::kNone;
  PerformancePipeline pipeline(*face_model, corr, rbf, neutral, options);
  const ArkitMapper arkit(*face_model, corr);
  HeadMotion head_motion(MeshFromHead(neutral, corr, mesh.positions_mm));
  std::unique_ptr<stream::OscStreamer> streamer;
  std::string stream_error;
  if (stream_url) try {
      streamer = std::make_unique<stream::OscStreamer>(*stream_url, *stream_format);
    } catch (const Error& e) {
      stream_error = e.what();
      std::fprintf(stderr, "%s\n", e.what());
    }
  stream::ReplayClock replay;
  std::unique_ptr<io::CompactGlbWriter> compact;
  if (max_keys == 0 && !character)
    compact = std::make_unique<io::CompactGlbWriter>(out_path, "facecap_face", mesh.positions_mm, mesh.triangles);
  // Geometric frames are made again from their DOFs (and the corrective layer's residuals) when the
  // compact writer reads them back, instead of spilling every vertex of every frame to disk.
  std::vector<std::vector<double>> frame_dofs;
  std::vector<std::vector<Eigen::Vector3d>> frame_residual_mm;
  std::vector<std::vector<bool>> frame_used;
  if (compact && !options.physical)
    compact->RegenerateFramesWith([&](int f, std::vector<Eigen::Vector3f>* positions_mm) {
      face_model->DeformGeometric(frame_dofs[f], positions_mm);
      if (pipeline.corrective_layer() && !frame_used[f].empty())
        pipeline.corrective_layer()->Apply(frame_residual_mm[f], frame_used[f], positions_mm);
    });
  io::ArkitTake arkit_take;
  std::unique_ptr<BlendshapeSolver> shape_solver;
  io::CharacterAnimation character_anim;
  std::vector<double> shape_rms;
  if (character) {
    std::vector<int> marker_vertex(corr.marker_count(), -1);
    for (const auto& [m, v] : corr.Pairs()) marker_vertex[m] = v;
    shape_solver = std::make_unique<BlendshapeSolver>(*character, marker_vertex);
  }

  io::MeshAnimation anim;
  anim.name = "facecap_face";
  anim.rest_positions_mm = mesh.positions_mm;
  anim.triangles = mesh.triangles;
  io::ContractionCurves curves;
  curves.dof_names = pipeline.ik_model().DofNames();
  curves.extra_names = io::CurvesExtraColumns();
  std::vector<double> rms, ik_ms, map_ms, deform_ms, iterations;
  std::optional<io::CompactGlbReport> compact_report;
  double worst_rms = 0;
  // --max-keyframes N: only the keys' meshes are kept (bounded memory on long takes: keyframe_plan.h).
  const int frame_count = static_cast<int>(take.in_head.size());
  const std::vector<int> keys =
      compact || character ? std::vector<int>{} : EvenlySpacedKeyframes(frame_count, max_keys);
  size_t next_key = 0;
  for (size_t f = 0; f < take.in_head.size(); ++f) {
    const double capture_s = args.Has("realtime") ? replay.WaitUntil(take.times_s[f]) : SteadyClockNowS();
    PerformedFrame out = pipeline.Process(take.in_head[f], take.frame_numbers[f], take.times_s[f], capture_s);
    const HeadSample head = head_motion.Add(CameraFromHeadFromMarkers(take.any_in_head[f], take.in_left[f]));
    const ArkitValues channels = arkit.Map(out);
    BlendshapeSolveSummary shapes;
    if (shape_solver) shapes = shape_solver->Solve(out.targets_mm, &channels);
    if (streamer) {
      stream::StreamFrame sf = stream::MakeStreamFrame(out, channels, head, curves.dof_names, take.labels,
                                                       take.any_in_head[f], take.status[f]);
      if (character) {  // the character's weights, by its own names
        sf.blend_names = character->target_names;
        sf.blend_values = shapes.weights;
      }
      streamer->Send(sf);
    }
    if (character) {
      character_anim.times_s.push_back(take.times_s[f]);
      character_anim.weights.push_back(shapes.weights);
      character_anim.head_rotations.push_back(head.rotation.cast<float>());
      character_anim.head_translations_mm.push_back(head.translation_mm.cast<float>());
      if (shapes.markers_used > 0) shape_rms.push_back(shapes.rms_residual_mm);
    }
    if (out.positions_mm.empty() && !character) face_model->DeformGeometric(ToStdVector(out.dofs), &out.positions_mm);
    const Eigen::Quaternionf head_rotation = head.rotation.cast<float>();
    const Eigen::Vector3f head_translation = head.translation_mm.cast<float>();
    if (compact) {
      if (!options.physical) {
        frame_dofs.push_back(ToStdVector(out.dofs));
        frame_residual_mm.push_back(out.corrective_residual_mm);
        frame_used.push_back(out.corrective_used);
      }
      compact->AddFrame(take.times_s[f], out.positions_mm, &head_rotation, &head_translation);
    } else if (!character && next_key < keys.size() && keys[next_key] == static_cast<int>(f)) {
      anim.times_s.push_back(take.times_s[f]);
      anim.frames_mm.push_back(std::move(out.positions_mm));
      anim.head_rotations.push_back(head_rotation);
      anim.head_translations_mm.push_back(head_translation);
      ++next_key;
    }
    curves.times_s.push_back(take.times_s[f]);
    curves.values.push_back(ToStdVector(out.dofs));
    curves.extra_values.push_back(io::CurvesExtraRow(channels, head));
    arkit_take.times_s.push_back(take.times_s[f] - take.times_s.front());
    arkit_take.values.push_back(channels);
    arkit_take.head_yaw_pitch_roll_rad.push_back(head.yaw_pitch_roll_rad);
    if (out.markers_used > 0) {
      rms.push_back(out.ik.rms_residual_mm);
      worst_rms = std::max(worst_rms, out.ik.rms_residual_mm);
    }
    iterations.push_back(out.ik.iterations);
    map_ms.push_back(out.timings.map_ms);
    ik_ms.push_back(out.timings.ik_ms);
    deform_ms.push_back(out.timings.deform_ms);
  }
  io::GltfExportReport report;
  if (compact) {
    const io::CompactGlbReport c = compact->Finish();
    report.keyframes = c.frames;
    report.vertices = c.vertices;
    report.bytes = c.bytes;
    report.duration_s = c.duration_s;
    compact_report = c;
  } else if (character) {
    report = io::ExportCharacterGlb(*character, character_anim, out_path);
  } else {
    io::GltfExportOptions gopt;
    gopt.max_keyframes = 0;  // the keys were chosen above
    report = io::ExportAnimatedGlb(anim, out_path, gopt);
  }
  if (args.Has("curves")) io::WriteContractionCsv(curves, args.Get("curves"));
  if (args.Has("arkit-csv")) {
    arkit_take.fps = FramesPerSecond(take.times_s);
    io::WriteArkitCsv(arkit_take, args.Get("arkit-csv"));
  }
  stream::StreamStats stream_stats;
  if (streamer) {
    stream_stats = streamer->stats();
    if (stream_stats.send_errors > 0 && stream_error.empty())
      stream_error = stream_stats.last_error + " (" + std::to_string(stream_stats.send_errors) + " of " +
                     std::to_string(stream_stats.send_errors + stream_stats.frames_sent) + " frames failed)";
  }
  if (args.Has("save-setup")) {
    setup.correspondences = corr;
    setup.neutral_in_head_mm = neutral;
    setup.rbf = rbf;
    if (character && setup.character_path.empty()) {  // recorded as the character, not as a mesh
      setup.character_path = std::filesystem::absolute(mesh_path).string();
      setup.character_shapes.clear();
      for (const std::string& shape : character_shapes)
        setup.character_shapes.push_back(std::filesystem::absolute(shape).string());
      setup.mesh_path.clear();
    } else if (setup.mesh_path.empty() && !character) {
      setup.mesh_path = mesh_path;
    }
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
    if (compact_report)
      j["glb"] = {{"components", compact_report->components},
                  {"max_error_mm", compact_report->max_error_mm},
                  {"moving_vertices", compact_report->moving_vertices},
                  {"grown", compact_report->components_grown},
                  {"temp_bytes", compact_report->temp_bytes}};
    if (args.Has("arkit-csv")) j["arkit_csv"] = args.Get("arkit-csv");
    if (character) {
      int named = 0;
      for (int i : shape_solver->arkit_index()) named += i >= 0;
      j["character"] = {{"targets", character->target_names.size()},
                        {"arkit_named", named},
                        {"marker_rms_mm", {{"median", Median(shape_rms)}}}};
    }
    if (stream_url) {
      j["stream"] = {{"url", stream_url->ToString()},
                     {"format", stream::StreamFormatName(*stream_format)},
                     {"frames_sent", stream_stats.frames_sent},
                     {"send_errors", stream_stats.send_errors},
                     {"bytes_sent", stream_stats.bytes_sent},
                     {"packets_per_s", stream_stats.packets_per_s},
                     {"replay_slips", replay.slips()},
                     {"latency_ms",
                      {{"median", NanToNull(stream_stats.latency_median_ms)},
                       {"p95", NanToNull(stream_stats.latency_p95_ms)},
                       {"max", NanToNull(stream_stats.latency_max_ms)}}}};
      if (!stream_error.empty()) j["stream"]["error"] = stream_error;
    }
    std::printf("%s\n", j.dump(2).c_str());
  } else {
    std::printf("%zu frames, %zu markers (%d paired, correspondences: %s), solver %s, %s mode\n", take.in_head.size(),
                take.labels.size(), corr.AssignedCount(), corr_source.c_str(), IkSolverName(options.ik.solver),
                DeformModeName(setup.mode));
    std::printf("IK residual: median %.3f mm, worst %.3f mm RMS; %.1f iterations per frame\n", Median(rms), worst_rms,
                mean_iters);
    std::printf("median per frame: map %.3f ms, IK %.3f ms, deform %.3f ms\n", Median(map_ms), Median(ik_ms),
                Median(deform_ms));
    std::printf("wrote %s: %d keyframes, %d vertices, %.1f MB\n", out_path.c_str(), report.keyframes, report.vertices,
                report.bytes / 1e6);
    if (character)
      std::printf("character %s: %zu own targets, weights solved per frame (marker RMS median %.3f mm)\n",
                  character->name.c_str(), character->target_names.size(), Median(shape_rms));
    if (compact_report)
      std::printf("compact glb: %d components over %d moving vertices, worst vertex %.4f mm\n",
                  compact_report->components, compact_report->moving_vertices, compact_report->max_error_mm);
    if (args.Has("curves")) std::printf("wrote %s\n", args.Get("curves").c_str());
    if (args.Has("arkit-csv")) std::printf("wrote %s\n", args.Get("arkit-csv").c_str());
    if (streamer)
      std::printf(
          "streamed %lld frames (%s) to %s: %.1f packets/s, capture -> sent latency median %.3f ms, "
          "p95 %.3f ms\n",
          static_cast<long long>(stream_stats.frames_sent), stream::StreamFormatName(*stream_format),
          stream_url->ToString().c_str(), stream_stats.packets_per_s, stream_stats.latency_median_ms,
          stream_stats.latency_p95_ms);
  }
  if (!stream_error.empty()) {
    std::fprintf(stderr, "stream failed: %s; the other outputs were written\n", stream_error.c_str());
    return 1;
  }
  return 0;
}

FACECAP_COMMAND({"perform", "drive the muscle face from tracked markers; export glTF + curves", kUsage, Run});

}  // namespace
}  // namespace facecap::app
