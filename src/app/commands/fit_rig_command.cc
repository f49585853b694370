// `facecap fit-rig`: per-actor calibration of the muscle rig (perform/actor_rig_fit.h) from a
// range-of-motion take given as scans: the neutral mesh and a handful of held expressions; the
// markers are where auto-suggest puts them on the neutral (as `facecap evaluate` does).
#include <cstdio>
#include <set>
#include <sstream>

#include "app/command.h"
#include "facecap/core/error.h"
#include "facecap/face/muscle_rig.h"
#include "facecap/perform/actor_rig_fit.h"
#include "facecap/perform/expression_evaluation.h"
#include "facecap/perform/setup_file.h"

namespace facecap::app {
namespace {

using namespace facecap::perform;

const char* kUsage =
    "facecap fit-rig --neutral NEUTRAL.obj --expressions DIR [--shapes a,b,...] [--layout LAYOUT.json]\n"
    "                [--out RIG.json] [--save-setup SETUP.json] [--iterations N] [--max-shift MM]\n"
    "  Fits each muscle's attachment, zone and fall-off of the default rig (carried onto the neutral)\n"
    "  to an actor's held expressions, bounded and regularised towards the default, so the IK\n"
    "  reproduces that actor's markers. Writes the fitted rig (on the neutral mesh's frame) to --out,\n"
    "  and/or a setup file naming the mesh with the rig inline (facecap perform --setup).\n"
    "  --shapes a,b,...   the held expressions to fit to (default: every mesh in DIR)\n";

std::set<std::string> SplitList(const std::string& s) {
  std::set<std::string> out;
  std::stringstream in(s);
  std::string item;
  while (std::getline(in, item, ','))
    if (!item.empty()) out.insert(item);
  return out;
}

int Run(const std::vector<std::string>& argv) {
  Args args(argv, {"neutral", "expressions", "shapes", "layout", "out", "save-setup", "iterations", "max-shift"}, {});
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
  ActorFitOptions fo;
  fo.outer_iterations = args.GetInt("iterations", fo.outer_iterations);
  fo.max_shift_mm = args.GetDouble("max-shift", fo.max_shift_mm);
  ActorFitSummary summary;
  const face::MuscleRig rig = FitRigToActor(evaluator.face(), evaluator.marker_vertices(), held, fo, &summary);
  if (args.Has("out")) face::SaveMuscleRig(rig, args.Get("out"));
  if (args.Has("save-setup")) {
    SetupFile setup;
    setup.mesh_path = args.Get("neutral");
    setup.muscle_rig = nlohmann::json::parse(face::MuscleRigToJsonText(rig));
    SaveSetup(setup, args.Get("save-setup"));
  }
  std::printf(
      "fitted %d muscles to %zu held expressions, %zu markers: IK residual %.3f -> %.3f mm RMS "
      "(%d iterations, %s)\n",
      summary.muscles_fitted, held.size(), evaluator.marker_vertices().size(), summary.initial_rms_mm,
      summary.final_rms_mm, summary.iterations, summary.message.c_str());
  return 0;
}

FACECAP_COMMAND({"fit-rig", "fit the muscle rig to an actor's held expressions (issue 12)", kUsage, Run});

}  // namespace
}  // namespace facecap::app
