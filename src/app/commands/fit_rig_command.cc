// `facecap fit-rig`: per-actor calibration of the muscle rig (perform/actor_rig_fit.h) from a
// range-of-motion take: either a tracked marker take (the marker CSV `facecap track` writes, with
// the setup that maps it: perform/rom_take.h), or scans (the neutral mesh and a handful of held
// expressions; the markers are where auto-suggest puts them on the neutral, as `facecap evaluate`).
// The take runs on the session's operations (it fits the project's rig and setup); the scans hold
// no project state (meshes in, a rig out) and call the fit directly.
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
#include "facecap/session/session.h"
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

// From a tracked take, on the session's operations (as the Perform view's Fit actor does):
// LoadTake; the setup's face, pairs, neutral and RBF onto the take (LoadSetup, refit_actor: a rig
// an earlier fit made is not started from), else the default face and Suggest; UseNeutralFrames;
// FitRbf when no RBF fits these pairs; FitActorRig; SaveSetup.
int RunFromTake(const Args& args) {
  const std::string take_path = args.Require("take");
  if (!args.Has("out") && !args.Has("save-setup")) throw Error("fit-rig: give --save-setup and/or --out");
  const std::string setup_path = args.Get("setup");
  session::Session session;
  session.log().SetEcho(false);  // the command prints its own messages
  session.WaitOrThrow(session.LoadTake(take_path));
  bool paired = false;
  if (!setup_path.empty()) {
    session::SetupLoadOptions load;
    load.onto_loaded_markers = true;
    load.refit_actor = true;
    session.WaitOrThrow(session.LoadSetup(setup_path, load));
    paired = session.mapping().correspondences.AssignedCount() > 0;
  } else {
    session.WaitOrThrow(session.LoadMeshAndRig("", ""));
  }
  RomDescription rom;
  if (args.Has("neutral-frames")) {
    const auto ranges = ParseFrameRanges(args.Get("neutral-frames"), "--neutral-frames");
    if (ranges.size() != 1) throw Error("--neutral-frames: give one range (A-B)");
    if (const session::Status st = session.UseNeutralFrames(ranges[0]); !st.ok) throw Error(st.message);
  }
  if (args.Has("holds")) rom.holds = ParseFrameRanges(args.Get("holds"), "--holds");
  if (!paired) {  // auto-suggested from the setup's layout, or the default one
    session.WaitOrThrow(session.Suggest());
    session.AcceptAllPairs();
  }
  session.mapping().correspondences.CheckAgainstMesh(session.face().rest.VertexCount(), "correspondences");
  if (!session.mapping().rbf) {
    const RbfFitSummary fitted = session.FitRbf();
    if (!fitted.converged) throw Error("fit-rig: the marker-to-mesh RBF: " + fitted.message);
  }
  session.WaitOrThrow(session.FitActorRig(rom, FitOptions(args)));
  const RomFit& fit = *session.face().actor_fit_result;
  if (args.Has("out")) face::SaveMuscleRig(fit.rig, args.Get("out"));
  if (args.Has("save-setup"))
    if (const session::Status st = session.SaveSetup(args.Get("save-setup")); !st.ok) throw Error(st.message);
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
