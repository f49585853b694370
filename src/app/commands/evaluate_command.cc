// `facecap evaluate`: issue 12's evaluation protocol on a neutral mesh and its expression meshes
// (perform/expression_evaluation.h): explained variance per expression and region, beside the
// thin-plate RBF baseline, with perfect tracking.
#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "app/command.h"
#include "facecap/core/error.h"
#include "facecap/core/file_io.h"
#include "facecap/face/muscle_rig.h"
#include "facecap/perform/expression_evaluation.h"

namespace facecap::app {
namespace {

using namespace facecap::perform;

const char* kUsage =
    "facecap evaluate --neutral NEUTRAL.obj --expressions DIR [--shapes a,b,...] [--exclude a,b,...]\n"
    "                 [--layout LAYOUT.json] [--rig RIG.json | --mesh-rig RIG.json]\n"
    "                 [--corrective none|surface] [--radius MM] [--effort MM2] [--smooth MM2] [--no-head-refine]\n"
    "                 [--min-muscle-weight W] [--trust-full Q] [--trust-none Q]\n"
    "                 [--plate-share S]\n"
    "                 [--markdown OUT.md] [--json] [--verbose]\n"
    "  Measures how faithfully the face model + IK reproduce real expressions (issue 12): markers on\n"
    "  the vertices auto-suggest picks on the neutral, moved exactly as each expression moves them,\n"
    "  solved as `facecap perform` does; every vertex moved > 0.5 mm is compared with the scan.\n"
    "  Explained = 1 - sum err^2 / sum disp^2, beside a thin-plate RBF of the marker displacements.\n"
    "  --neutral, --expressions  the neutral mesh and a folder of expression meshes (same vertices)\n"
    "  --shapes, --exclude       evaluate only / all but these expressions (names without .obj)\n"
    "  --layout FILE             a marker layout (default: assets/markers/default_12.json)\n"
    "  --rig FILE                a rig for the default face, carried onto the neutral (default rig)\n"
    "  --mesh-rig FILE           a rig already on the neutral mesh (e.g. from facecap fit-rig)\n"
    "  --corrective KIND         the layer after the IK: surface (default) or none (pure muscles)\n"
    "  --radius MM               the corrective layer's support (surface mm)\n"
    "  --effort MM2              the IK's effort prior for an underdetermined solve (mm^2)\n"
    "  --smooth MM2              the IK's surface smoothness prior for an underdetermined solve (mm^2)\n"
    "  --no-head-refine          solve without the IK's head-frame refinement\n"
    "  --min-muscle-weight W     the share of the muscles kept where they explain the markers poorly\n"
    "                            (0..1, default 0.2; 1 = muscles + correction always, session 4's layer)\n"
    "  --trust-full Q, --trust-none Q  the muscles' miss ratio q at which that share starts to fall\n"
    "                            (default 0.2) and reaches W (default 0.4)\n"
    "  --plate-share S           the share of the motion the muscles are not trusted with that a thin\n"
    "                            plate spreads (0..1, default 0.5; 0 = the surface RBF only, session 6)\n"
    "  --markdown FILE           also write the tables (markdown) to FILE\n"
    "  --json                    print a JSON report instead of the tables\n"
    "  --verbose                 also print each expression's marker moves, IK residuals and DOFs\n";

std::set<std::string> SplitList(const std::string& s) {
  std::set<std::string> out;
  std::stringstream in(s);
  std::string item;
  while (std::getline(in, item, ','))
    if (!item.empty()) out.insert(item);
  return out;
}

nlohmann::json SumsJson(const ScoreSums& s) {
  return {{"vertices", s.vertices},
          {"explained", s.Explained()},
          {"baseline_explained", s.BaselineExplained()},
          {"displacement_sq_mm2", s.displacement_sq},
          {"error_sq_mm2", s.error_sq},
          {"baseline_error_sq_mm2", s.baseline_error_sq}};
}

int Run(const std::vector<std::string>& argv) {
  Args args(argv,
            {"neutral", "expressions", "shapes", "exclude", "layout", "rig", "mesh-rig", "corrective", "radius",
             "markdown", "effort", "smooth", "min-muscle-weight", "trust-full", "trust-none", "plate-share"},
            {"json", "no-head-refine", "verbose"});
  const ExpressionSet set = LoadExpressionSet(args.Require("neutral"), args.Require("expressions"));
  std::vector<ExpressionShape> shapes;
  const std::set<std::string> only = SplitList(args.Get("shapes")), exclude = SplitList(args.Get("exclude"));
  for (const auto& s : set.shapes)
    if ((only.empty() || only.count(s.name)) && !exclude.count(s.name)) shapes.push_back(s);
  if (shapes.empty()) throw Error("evaluate: no expression left after --shapes/--exclude");

  EvaluationOptions options;
  if (args.Has("layout")) options.layout = LoadTrackingLayout(args.Get("layout"));
  if (args.Has("rig") && args.Has("mesh-rig")) throw Error("evaluate: give --rig or --mesh-rig, not both");
  options.rig_path = args.Get("rig");
  if (args.Has("mesh-rig")) options.rig = face::LoadMuscleRig(args.Get("mesh-rig"));
  if (args.Has("corrective")) {
    const auto k = ParseCorrectiveKind(args.Get("corrective"));
    if (!k) throw Error("--corrective must be none or surface, got '" + args.Get("corrective") + "'");
    options.pipeline.corrective.kind = *k;
  }
  options.pipeline.corrective.radius_mm = args.GetDouble("radius", options.pipeline.corrective.radius_mm);
  CorrectiveOptions& corrective = options.pipeline.corrective;
  corrective.min_muscle_weight = args.GetDouble("min-muscle-weight", corrective.min_muscle_weight, 0.0, 1.0);
  corrective.trust_full_below = args.GetDouble("trust-full", corrective.trust_full_below, 0.0, 1e3);
  corrective.trust_none_above = args.GetDouble("trust-none", corrective.trust_none_above, 0.0, 1e3);
  corrective.plate_share = args.GetDouble("plate-share", corrective.plate_share, 0.0, 1.0);
  if (args.Has("no-head-refine")) options.pipeline.ik.refine_head_frame = false;
  IkOptions& ik = options.pipeline.ik;
  ik.effort_weight_underdetermined = args.GetDouble("effort", ik.effort_weight_underdetermined, 0.0, 1e6);
  ik.smoothness_weight_underdetermined = args.GetDouble("smooth", ik.smoothness_weight_underdetermined, 0.0, 1e9);

  ExpressionEvaluator evaluator(set.neutral, options);
  const EvaluationReport report = evaluator.EvaluateAll(shapes);
  if (args.Has("markdown")) WriteFileAtomically(args.Get("markdown"), report.Markdown());
  if (args.Has("json")) {
    nlohmann::json j;
    j["markers"] = report.markers;
    j["marker_vertices"] = evaluator.marker_vertices();
    j["overall"] = SumsJson(report.overall);
    j["mean_ik_rms_mm"] = report.mean_ik_rms_mm;
    j["mean_final_rms_mm"] = report.mean_final_rms_mm;
    j["worse_than_baseline"] = report.worse_than_baseline;
    for (const auto& e : report.expressions) {
      nlohmann::json je = SumsJson(e.all);
      je["name"] = e.name;
      je["max_marker_move_mm"] = e.max_marker_move_mm;
      je["ik_rms_mm"] = e.ik_rms_mm;
      je["final_rms_mm"] = e.final_rms_mm;
      for (size_t r = 0; r < e.regions.size(); ++r) je["regions"][report.region_names[r]] = SumsJson(e.regions[r]);
      j["expressions"].push_back(je);
    }
    for (size_t r = 0; r < report.regions.size(); ++r)
      j["regions"][report.region_names[r]] = SumsJson(report.regions[r]);
    std::printf("%s\n", j.dump(2).c_str());
  } else {
    std::printf("%s", report.Markdown().c_str());
  }
  if (args.Has("verbose"))
    for (const auto& e : report.expressions) {
      std::printf("%-16s", e.name.c_str());
      for (size_t i = 0; i < e.marker_move_mm.size(); ++i)
        std::printf(" %s %.1f/%.1f", evaluator.marker_names()[i].substr(0, 7).c_str(), e.marker_move_mm[i],
                    e.marker_ik_residual_mm[i]);
      std::printf("\n    dofs:");
      for (int d = 0; d < e.dofs.size(); ++d)
        if (std::abs(e.dofs(d)) > 0.05) std::printf(" %s=%.2f", evaluator.face().DofName(d).c_str(), e.dofs(d));
      std::printf("\n");
    }
  return 0;
}

FACECAP_COMMAND({"evaluate", "measure the face model + IK on real expression meshes (issue 12)", kUsage, Run});

}  // namespace
}  // namespace facecap::app
