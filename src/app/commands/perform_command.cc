// `facecap perform`: a tracked marker file -> muscle IK -> the animated face as glTF (issue 7). The
// work is the studio's: the session's operations (LoadTake, LoadSetup / LoadMeshAndRig /
// LoadCharacter, Suggest or UseCorrespondences, FitRbf, ProcessTake, Export, SaveSetup) run to their
// end; this file parses the options and reports.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>

#include "app/command.h"
#include "facecap/core/error.h"
#include "facecap/core/json_file.h"
#include "facecap/io/character_glb.h"
#include "facecap/perform/arkit_channels.h"
#include "facecap/session/session.h"
#include "facecap/stream/osc_streamer.h"

namespace facecap::app {
namespace {

using namespace facecap::perform;
using session::ExportKind;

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

nlohmann::json NanToNull(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(); }

double Median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

void ThrowUnlessOk(const session::Status& status) {
  if (!status.ok) throw Error(status.message);
}

// What the recording says about the IK, per frame.
struct PerformStats {
  std::vector<double> rms, iterations, map_ms, ik_ms, deform_ms, shape_rms;
  double worst_rms = 0;
  double mean_iterations = 0;
};

PerformStats Summarise(const session::PerformanceRecording& rec) {
  PerformStats s;
  for (const session::RecordedFrame& f : rec.frames) {
    if (f.markers_used > 0) {
      s.rms.push_back(f.ik_rms_mm);
      s.worst_rms = std::max(s.worst_rms, f.ik_rms_mm);
    }
    s.iterations.push_back(f.ik_iterations);
    s.map_ms.push_back(f.timings.map_ms);
    s.ik_ms.push_back(f.timings.ik_ms);
    s.deform_ms.push_back(f.timings.deform_ms);
    if (std::isfinite(f.character_rms_mm)) s.shape_rms.push_back(f.character_rms_mm);
  }
  for (double i : s.iterations) s.mean_iterations += i / s.iterations.size();
  return s;
}

int Run(const std::vector<std::string>& argv) {
  Args args(argv,
            {"markers", "setup", "mesh", "rig", "correspondences", "solver", "mode", "out", "curves", "kernel",
             "max-keyframes", "save-setup", "layout", "corrective", "arkit-csv", "stream", "stream-format", "shapes"},
            {"json", "use-carried", "realtime"});
  const std::string markers_path = args.Require("markers");
  const std::string out_path = args.Require("out");
  const bool with_setup = args.Has("setup");
  if (with_setup && (args.Has("mesh") || args.Has("rig") || args.Has("correspondences")))
    throw Error(
        "--setup already names the mesh, rig and correspondences; do not combine it with "
        "--mesh/--rig/--correspondences");
  std::optional<IkSolverKind> solver;
  if (args.Has("solver") && !(solver = ParseIkSolver(args.Get("solver"))))
    throw Error("--solver must be jt or dls, got '" + args.Get("solver") + "'");
  std::optional<DeformMode> mode;
  if (args.Has("mode") && !(mode = ParseDeformMode(args.Get("mode"))))
    throw Error("--mode must be geometric or physical, got '" + args.Get("mode") + "'");
  std::optional<RbfKernel> kernel;
  if (args.Has("kernel") && !(kernel = ParseRbfKernel(args.Get("kernel"))))
    throw Error("--kernel: unknown kernel '" + args.Get("kernel") + "'");
  std::optional<CorrectiveKind> corrective;
  if (args.Has("corrective") && !(corrective = ParseCorrectiveKind(args.Get("corrective"))))
    throw Error("--corrective must be none or surface, got '" + args.Get("corrective") + "'");
  const int max_keys = args.GetInt("max-keyframes", 0, 0);  // 0: the compact export
  // Streaming: a malformed URL or format stops the run before anything is written; a host that does
  // not resolve or a local port in use is reported, and the other outputs are still written.
  std::optional<stream::OscUrl> stream_url;
  if (args.Has("stream")) stream_url = stream::ParseOscUrl(args.Get("stream"));
  const auto stream_format = stream::ParseStreamFormat(args.Get("stream-format", "vmc"));
  if (!stream_format) throw Error("--stream-format must be vmc or facecap, got '" + args.Get("stream-format") + "'");
  if (args.Has("stream-format") && !stream_url) throw Error("--stream-format needs --stream osc://HOST:PORT");

  session::Session s;
  s.log().SetEcho(false);  // the command prints its own report
  s.WaitOrThrow(s.LoadTake(markers_path, args.Has("use-carried")));
  // The face: the setup's (mesh or character, its rig), a character with its own blendshapes, or a mesh and rig.
  const std::string mesh_path = args.Get("mesh"), rig_path = args.Get("rig");
  if (with_setup) {
    s.WaitOrThrow(s.LoadSetup(args.Get("setup"), {/*onto_loaded_markers=*/true}));
  } else if (io::IsCharacterGlbPath(mesh_path) || args.Has("shapes")) {
    const std::vector<std::string> shapes =
        io::IsCharacterGlbPath(mesh_path) ? std::vector<std::string>{} : io::ListShapeObjs(args.Get("shapes"));
    s.WaitOrThrow(s.LoadCharacter(mesh_path, shapes, rig_path));
  } else {
    s.WaitOrThrow(s.LoadMeshAndRig(mesh_path, rig_path));
  }
  if (solver) s.SetIkSolver(*solver);
  if (mode) s.SetDeformMode(*mode);
  if (corrective) {
    CorrectiveOptions c = s.ik().corrective;
    c.kind = *corrective;
    s.SetCorrective(c);
  }
  if (kernel) {  // refit with the kernel asked for
    RbfOptions o = s.mapping().rbf_options;
    o.kernel = *kernel;
    s.SetRbfOptions(o);
  }

  // Correspondences: the setup's, a file, or auto-suggested from the marker layout.
  std::string corr_source;
  const std::string corr_arg = args.Get("correspondences", "auto");
  if (with_setup && s.mapping().correspondences.AssignedCount() > 0) {
    corr_source = "setup";
  } else if (corr_arg != "auto") {
    const nlohmann::json j = ReadJsonFile(corr_arg, "correspondences file");
    ThrowUnlessOk(s.UseCorrespondences(
        Correspondences::FromJson(j.contains("correspondences") ? j["correspondences"] : j, corr_arg), corr_arg));
    corr_source = corr_arg;
  } else {
    if (args.Has("layout")) ThrowUnlessOk(s.UseMappingLayout(args.Get("layout")));  // kept by --save-setup
    s.WaitOrThrow(s.Suggest());
    corr_source = "auto";
  }
  s.mapping().correspondences.CheckAgainstMesh(s.face().rest.VertexCount(), "correspondences");
  if (!s.mapping().rbf) {
    const RbfFitSummary fit = s.FitRbf();
    if (!s.mapping().rbf) throw Error(fit.message);
  }

  std::string stream_error;
  if (stream_url) {
    session::StreamRequest request;
    request.host = stream_url->host;
    request.port = stream_url->port;
    request.local_port = stream_url->local_port;
    request.format = *stream_format;
    const session::Status opened = s.StartStream(request);
    if (!opened.ok) {
      stream_error = opened.message;
      std::fprintf(stderr, "%s\n", opened.message.c_str());
    }
  }
  session::ProcessOptions process;
  process.realtime = args.Has("realtime");
  process.simulate_tissue = true;  // physical mode: the glb is the tissue's skin
  process.corrective = true;       // the setup's / --corrective's layer (default: surface)
  s.WaitOrThrow(s.ProcessTake(process));

  session::ExportOptions exported;
  exported.path = out_path;
  exported.max_keyframes = max_keys;
  exported.glb_name = "facecap_face";
  s.WaitOrThrow(s.Export(ExportKind::kGlb, exported));
  if (args.Has("curves")) {
    exported.path = args.Get("curves");
    s.WaitOrThrow(s.Export(ExportKind::kCurves, exported));
  }
  if (args.Has("arkit-csv")) {
    exported.path = args.Get("arkit-csv");
    s.WaitOrThrow(s.Export(ExportKind::kArkitCsv, exported));
  }
  stream::StreamStats stream_stats;
  if (s.streaming().on()) {
    stream_stats = s.streaming().link->stats();
    if (stream_stats.send_errors > 0 && stream_error.empty())
      stream_error = stream_stats.last_error + " (" + std::to_string(stream_stats.send_errors) + " of " +
                     std::to_string(stream_stats.send_errors + stream_stats.frames_sent) + " frames failed)";
  }
  if (args.Has("save-setup")) ThrowUnlessOk(s.SaveSetup(args.Get("save-setup")));

  const session::PerformanceRecording& rec = *s.recording().recording;
  const PerformStats st = Summarise(rec);
  const session::ExportReport& report = s.exports().last[static_cast<int>(ExportKind::kGlb)].report;
  const Correspondences& corr = s.mapping().correspondences;
  const Character* character = s.character().character.get();
  const char* solver_name = IkSolverName(s.ik().solver);
  const char* mode_name = DeformModeName(s.ik().mode);
  if (args.Has("json")) {
    nlohmann::json j;
    j["frames"] = rec.frame_count();
    j["markers"] = s.mapping().names.size();
    j["markers_paired"] = corr.AssignedCount();
    j["correspondences"] = corr_source;
    j["solver"] = solver_name;
    j["mode"] = mode_name;
    j["rbf_kernel"] = RbfKernelName(s.mapping().rbf->options().kernel);
    j["ik_residual_mm"] = {{"median", Median(st.rms)}, {"max", st.worst_rms}};
    j["ik_iterations_mean"] = st.mean_iterations;
    j["stage_ms"] = {{"map", Median(st.map_ms)}, {"ik", Median(st.ik_ms)}, {"deform", Median(st.deform_ms)}};
    j["out"] = out_path;
    j["keyframes"] = report.glb.keyframes;
    j["bytes"] = report.glb.bytes;
    if (args.Has("curves")) j["curves"] = args.Get("curves");
    if (report.compact)
      j["glb"] = {{"components", report.compact->components},
                  {"max_error_mm", report.compact->max_error_mm},
                  {"moving_vertices", report.compact->moving_vertices},
                  {"grown", report.compact->components_grown},
                  {"temp_bytes", report.compact->temp_bytes}};
    if (args.Has("arkit-csv")) j["arkit_csv"] = args.Get("arkit-csv");
    if (character) {
      int named = 0;
      for (const std::string& t : character->target_names) named += ArkitChannelIndex(t).has_value();
      j["character"] = {{"targets", character->target_names.size()},
                        {"arkit_named", named},
                        {"marker_rms_mm", {{"median", Median(st.shape_rms)}}}};
    }
    if (stream_url) {
      j["stream"] = {{"url", stream_url->ToString()},
                     {"format", stream::StreamFormatName(*stream_format)},
                     {"frames_sent", stream_stats.frames_sent},
                     {"send_errors", stream_stats.send_errors},
                     {"bytes_sent", stream_stats.bytes_sent},
                     {"packets_per_s", stream_stats.packets_per_s},
                     {"replay_slips", rec.replay_slips},
                     {"latency_ms",
                      {{"median", NanToNull(stream_stats.latency_median_ms)},
                       {"p95", NanToNull(stream_stats.latency_p95_ms)},
                       {"max", NanToNull(stream_stats.latency_max_ms)}}}};
      if (!stream_error.empty()) j["stream"]["error"] = stream_error;
    }
    std::printf("%s\n", j.dump(2).c_str());
  } else {
    std::printf("%d frames, %zu markers (%d paired, correspondences: %s), solver %s, %s mode\n", rec.frame_count(),
                s.mapping().names.size(), corr.AssignedCount(), corr_source.c_str(), solver_name, mode_name);
    std::printf("IK residual: median %.3f mm, worst %.3f mm RMS; %.1f iterations per frame\n", Median(st.rms),
                st.worst_rms, st.mean_iterations);
    std::printf("median per frame: map %.3f ms, IK %.3f ms, deform %.3f ms\n", Median(st.map_ms), Median(st.ik_ms),
                Median(st.deform_ms));
    std::printf("wrote %s: %d keyframes, %d vertices, %.1f MB\n", out_path.c_str(), report.glb.keyframes,
                report.glb.vertices, report.glb.bytes / 1e6);
    if (character)
      std::printf("character %s: %zu own targets, weights solved per frame (marker RMS median %.3f mm)\n",
                  character->name.c_str(), character->target_names.size(), Median(st.shape_rms));
    if (report.compact)
      std::printf("compact glb: %d components over %d moving vertices, worst vertex %.4f mm\n",
                  report.compact->components, report.compact->moving_vertices, report.compact->max_error_mm);
    if (args.Has("curves")) std::printf("wrote %s\n", args.Get("curves").c_str());
    if (args.Has("arkit-csv")) std::printf("wrote %s\n", args.Get("arkit-csv").c_str());
    if (s.streaming().on())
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
