// `facecap fit-rig`: per-actor calibration of the muscle rig (perform/actor_rig_fit.h) from a
// range-of-motion take: either a tracked marker take (the marker CSV `facecap track` writes, with
// the setup that maps it: perform/rom_take.h), or scans (the neutral mesh and a handful of held
// expressions; the markers are where auto-suggest puts them on the neutral, as `facecap evaluate`).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <set>
#include <sstream>

#include "app/command.h"
#include "facecap/core/error.h"
#include "facecap/core/mesh_io.h"
#include "facecap/face/muscle_rig.h"
#include "facecap/perform/actor_rig_fit.h"
#include "facecap/perform/expression_evaluation.h"
#include "facecap/perform/face_loading.h"
#include "facecap/perform/layout_on_mesh.h"
#include "facecap/perform/performance_pipeline.h"
#include "facecap/perform/rom_take.h"
#include "facecap/perform/setup_file.h"
#include "facecap/session/marker_take.h"
#include "facecap/tracking/marker_layout.h"

namespace facecap::app {
namespace {

using namespace facecap::perform;

const char* kUsage =
    "facecap fit-rig --take MARKERS.csv [--setup S.json] [--neutral-frames A-B] [--holds RANGES]\n"
    "                [--save-setup OUT.json] [--out RIG.json] [--iterations N] [--max-shift MM]\n"
    "facecap fit-rig --neutral NEUTRAL.obj --expressions DIR [--shapes a,b,...] [--layout LAYOUT.json]\n"
    "                [--out RIG.json] [--save-setup SETUP.json] [--iterations N] [--max-shift MM]\n"
    "  Fits each muscle's attachment, zone and fall-off of the rig to an actor's held expressions,\n"
    "  bounded and regularised towards the default, so the IK reproduces that actor's markers.\n"
    "  From a tracked range-of-motion take (the actor holds a neutral and a handful of expressions):\n"
    "  --take FILE           the marker CSV (facecap track) of the take\n"
    "  --setup FILE          the setup that maps it (mesh, rig, correspondences, RBF, neutral); without\n"
    "                        it: the default face, rig and auto-suggested correspondences\n"
    "  --neutral-frames A-B  the frames of the neutral (default: the setup's neutral, else the take's)\n"
    "  --holds RANGES        the held expressions, e.g. 40-60,smile:90-110 (default: found in the take:\n"
    "                        runs of at least 6 still frames away from the neutral)\n"
    "  --save-setup FILE     the setup with the fitted rig inline and a record of the fit (actor_fit)\n"
    "  From scans (each mesh in DIR an expression of NEUTRAL, same vertices):\n"
    "  --shapes a,b,...      the held expressions to fit to (default: every mesh in DIR)\n"
    "  --out FILE            the fitted rig (on the mesh's frame)\n";

std::set<std::string> SplitList(const std::string& s) {
  std::set<std::string> out;
  std::stringstream in(s);
  std::string item;
  while (std::getline(in, item, ','))
    if (!item.empty()) out.insert(item);
  return out;
}

ActorFitOptions FitOptions(const Args& args) {
  ActorFitOptions fo;
  fo.outer_iterations = args.GetInt("iterations", fo.outer_iterations, 1, 100);
  fo.max_shift_mm = args.GetDouble("max-shift", fo.max_shift_mm, 0.0, 50.0);
  return fo;
}

void PrintSummary(const ActorFitSummary& s, size_t holds, size_t markers) {
  std::printf(
      "fitted %d muscles to %zu held expressions, %zu markers: IK residual %.3f -> %.3f mm RMS "
      "(%d iterations, %s)\n",
      s.muscles_fitted, holds, markers, s.initial_rms_mm, s.final_rms_mm, s.iterations, s.message.c_str());
}

// The face a setup names: its mesh (or the default face) and the rig it holds inline, unless that
// rig came from an earlier actor fit (the fit starts again from the mesh's own rig), else its rig
// file, else the mesh's default rig.
std::unique_ptr<face::FaceModel> FaceForSetup(const SetupFile& setup, const std::string& setup_path) {
  const std::string mesh_path = ResolveSetupPath(setup_path, setup.mesh_path);
  const std::string rig_path = ResolveSetupPath(setup_path, setup.muscle_rig_path);
  if (rig_path.empty() && !setup.muscle_rig.is_null() && setup.actor_fit.is_null()) {
    Mesh mesh = mesh_path.empty() ? LoadMesh(DefaultFaceMeshPath(), {MeshUnits::kMillimetres}) : LoadMesh(mesh_path);
    return std::make_unique<face::FaceModel>(
        std::move(mesh), face::MuscleRigFromJsonText(setup.muscle_rig.dump(), setup_path + ": muscle_rig"));
  }
  return LoadFaceModel(mesh_path, rig_path);
}

int RunFromTake(const Args& args) {
  const std::string take_path = args.Require("take");
  if (!args.Has("out") && !args.Has("save-setup")) throw Error("fit-rig: give --save-setup and/or --out");
  SetupFile setup;
  const std::string setup_path = args.Get("setup");
  if (!setup_path.empty()) setup = LoadSetup(setup_path);
  const session::MarkerTake take = session::LoadMarkerTake(take_path);
  const std::unique_ptr<face::FaceModel> face = FaceForSetup(setup, setup_path);
  const Mesh& mesh = face->rest();

  // The neutral (take order): the setup's for the markers it knows, else the take's.
  std::vector<Eigen::Vector3d> neutral = take.neutral_in_head_mm;
  const auto& setup_names = setup.correspondences.marker_names();
  if (setup.neutral_in_head_mm.size() == setup_names.size())
    for (size_t i = 0; i < take.names.size(); ++i) {
      const auto it = std::find(setup_names.begin(), setup_names.end(), take.names[i]);
      if (it != setup_names.end() && setup.neutral_in_head_mm[it - setup_names.begin()].allFinite())
        neutral[i] = setup.neutral_in_head_mm[it - setup_names.begin()];
    }
  RomDescription rom;
  if (args.Has("neutral-frames")) {
    const auto ranges = ParseFrameRanges(args.Get("neutral-frames"), "--neutral-frames");
    if (ranges.size() != 1) throw Error("--neutral-frames: give one range (A-B)");
    neutral = MeanPose(take.in_head_mm, take.frame_numbers, ranges[0]);
  }
  if (args.Has("holds")) rom.holds = ParseFrameRanges(args.Get("holds"), "--holds");

  // Correspondences (take order): the setup's by name, else auto-suggested from the layout.
  Correspondences corr(take.names);
  if (setup.correspondences.AssignedCount() > 0) {
    for (int i = 0; i < setup.correspondences.marker_count(); ++i) {
      const auto v = setup.correspondences.VertexOf(i);
      const auto it = std::find(take.names.begin(), take.names.end(), setup_names[i]);
      if (v && it != take.names.end()) corr.Set(static_cast<int>(it - take.names.begin()), *v);
    }
    if (corr.AssignedCount() == 0)
      throw Error(setup_path + ": no marker of its correspondences is in " + take_path + " (names differ?)");
  } else {
    const MarkerLayout layout = setup.marker_layout.is_null()
                                    ? LoadDefaultTrackingLayout()
                                    : MarkerLayoutFromJson(setup.marker_layout, setup_path + ": marker_layout");
    const Mesh default_face = LoadMesh(DefaultFaceMeshPath(), {MeshUnits::kMillimetres});
    corr = SuggestFromLayout(layout, take.names, neutral, mesh, default_face, setup.mesh_path.empty()).correspondences;
  }
  corr.CheckAgainstMesh(mesh.VertexCount(), "correspondences");
  // The marker -> mesh map: the setup's when it was fitted for these pairs, else fitted on the neutral.
  const bool setup_rbf = setup.rbf && setup.rbf->IsFitted() && !args.Has("neutral-frames") &&
                         setup.correspondences.marker_names() == take.names;
  const Rbf3d rbf = setup_rbf ? *setup.rbf : FitMarkerToMeshRbf(neutral, corr, mesh.positions_mm, setup.rbf_options);

  const RomFit fit = FitRigToRomTake(*face, corr, rbf, take.names, take.in_head_mm, take.frame_numbers, neutral, rom,
                                     FitOptions(args));
  if (args.Has("out")) face::SaveMuscleRig(fit.rig, args.Get("out"));
  if (args.Has("save-setup")) {
    SetupFile out = setup;
    out.mesh_path = ResolveSetupPath(setup_path, setup.mesh_path);
    out.muscle_rig_path.clear();
    out.muscle_rig = nlohmann::json::parse(face::MuscleRigToJsonText(fit.rig));
    nlohmann::json record = fit.ToJson(take_path);
    if (args.Has("neutral-frames")) record["neutral"] = args.Get("neutral-frames");
    out.actor_fit = record;
    out.correspondences = corr;
    out.neutral_in_head_mm = neutral;
    out.rbf = rbf;
    SaveSetup(out, args.Get("save-setup"));
  }
  for (const auto& h : fit.holds) std::printf("hold %s\n", h.ToString().c_str());
  PrintSummary(fit.summary, fit.holds.size(), fit.markers.size());
  return 0;
}

int RunFromScans(const Args& args) {
  if (!args.Has("out") && !args.Has("save-setup")) throw Error("fit-rig: give --out and/or --save-setup");
  const ExpressionSet set = LoadExpressionSet(args.Require("neutral"), args.Require("expressions"));
  const std::set<std::string> only = SplitList(args.Get("shapes"));
  EvaluationOptions eo;
  if (args.Has("layout")) eo.layout = LoadTrackingLayout(args.Get("layout"));
  const ExpressionEvaluator evaluator(set.neutral, eo);
  std::vector<std::vector<Eigen::Vector3d>> held;
  std::vector<std::string> names;
  for (const auto& s : set.shapes) {
    if (!only.empty() && !only.count(s.name)) continue;
    names.push_back(s.name);
    held.emplace_back();
    for (int v : evaluator.marker_vertices()) held.back().push_back(s.positions_mm[v].cast<double>());
  }
  if (held.empty()) throw Error("fit-rig: no held expression selected");
  ActorFitSummary summary;
  const face::MuscleRig rig =
      FitRigToActor(evaluator.face(), evaluator.marker_vertices(), held, FitOptions(args), &summary);
  if (args.Has("out")) face::SaveMuscleRig(rig, args.Get("out"));
  if (args.Has("save-setup")) {
    SetupFile setup;
    setup.mesh_path = args.Get("neutral");
    setup.muscle_rig = nlohmann::json::parse(face::MuscleRigToJsonText(rig));
    setup.actor_fit = {{"scans", args.Get("expressions")},
                       {"holds", names},
                       {"initial_rms_mm", summary.initial_rms_mm},
                       {"final_rms_mm", summary.final_rms_mm},
                       {"muscles_fitted", summary.muscles_fitted}};
    SaveSetup(setup, args.Get("save-setup"));
  }
  PrintSummary(summary, held.size(), evaluator.marker_vertices().size());
  return 0;
}

int Run(const std::vector<std::string>& argv) {
  Args args(argv,
            {"take", "setup", "neutral-frames", "holds", "neutral", "expressions", "shapes", "layout", "out",
             "save-setup", "iterations", "max-shift"},
            {});
  if (args.Has("take") && (args.Has("neutral") || args.Has("expressions")))
    throw Error("fit-rig: give a tracked take (--take) or scans (--neutral, --expressions), not both");
  if (!args.Has("take") && (args.Has("setup") || args.Has("holds") || args.Has("neutral-frames")))
    throw Error("fit-rig: --setup, --holds and --neutral-frames go with --take");
  return args.Has("take") ? RunFromTake(args) : RunFromScans(args);
}

FACECAP_COMMAND({"fit-rig", "fit the muscle rig to an actor's range-of-motion take or scans (issue 12)", kUsage, Run});

}  // namespace
}  // namespace facecap::app
