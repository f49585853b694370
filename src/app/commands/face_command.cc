// `facecap face`: deforms a face mesh by its muscle rig (geometric or layered-tissue mode) and
// writes the result with the input's vertex order. The face is loaded and posed through the
// session's operations (LoadMeshAndRig, SetPose), as the studio's Face step poses it.
#include <cmath>
#include <iostream>

#include "app/command.h"
#include "facecap/core/error.h"
#include "facecap/core/mesh_io.h"
#include "facecap/face/expressions.h"
#include "facecap/face/face_model.h"
#include "facecap/face/tissue_model.h"
#include "facecap/session/session.h"

namespace facecap::app {
namespace {

int Run(const std::vector<std::string>& argv) {
  Args args(argv, {"mesh", "rig", "expressions", "expression", "intensity", "set", "mode", "frames", "out"}, {});
  const std::string out = args.Require("out");
  // As `perform` does: a mesh without --rig gets the default rig carried onto it (rig_transfer.h).
  const std::string mesh_path = args.Get("mesh"), rig_path = args.Get("rig");
  const std::string mode = args.Get("mode", "geometric");
  if (mode != "geometric" && mode != "physical")
    throw Error("--mode must be 'geometric' or 'physical', not '" + mode + "'");
  if (args.Has("expression") && args.Has("set"))
    throw Error("give either --expression NAME [--intensity X] or --set muscle=value, not both");
  if (args.Has("intensity") && !args.Has("expression")) throw Error("--intensity needs --expression NAME");
  session::Session session;
  session.log().SetEcho(false);  // the command prints its own messages
  session.WaitOrThrow(session.LoadMeshAndRig(mesh_path, rig_path));
  const face::FaceModel& model = *session.face().model;
  const MeshLoadReport& mesh_report = session.face().report;
  std::vector<double> dofs = model.RestDofs();
  if (args.Has("expression")) {
    const auto expressions =
        args.Has("expressions") ? face::LoadExpressions(args.Get("expressions")) : session.face().expressions;
    const double intensity = args.GetDouble("intensity", 1.0, 0.0, 10.0);
    dofs = face::ExpressionDofs(model.rig(), face::FindExpression(expressions, args.Get("expression")), intensity);
  }
  for (const std::string& item : args.Values("set")) {
    const size_t eq = item.find('=');
    if (eq == std::string::npos) throw Error("--set '" + item + "': expected muscle=value");
    const std::string name = item.substr(0, eq);
    const int k = model.FindDof(name);
    if (k < 0) throw Error("--set '" + item + "': the rig has no muscle or jaw named '" + name + "'");
    char* end = nullptr;
    const double value = std::strtod(item.c_str() + eq + 1, &end);
    if (end == item.c_str() + eq + 1 || *end != '\0' || !std::isfinite(value))
      throw Error("--set '" + item + "': '" + item.substr(eq + 1) + "' is not a number");
    dofs[k] = value;
  }
  session.SetPose(dofs);  // clamped to the rig's ranges
  const std::vector<double>& clamped = session.pose().dofs;
  for (int k = 0; k < model.DofCount(); ++k)
    if (clamped[k] != dofs[k])
      std::cerr << "note: " << model.DofName(k) << " = " << dofs[k] << " clamped to " << clamped[k] << "\n";
  std::vector<Eigen::Vector3f> positions;
  if (mode == "geometric") {
    model.DeformGeometric(clamped, &positions);
  } else {
    face::TissueModel tissue(model);
    tissue.SetDofs(clamped);
    const int frames = args.GetInt("frames", 300, 1, 1000000);
    const face::TissueSettleSummary s = tissue.Settle(frames, 1e-2);
    std::cout << "tissue: " << s.message << " (" << tissue.SubstepsPerFrame() << " substeps per 60 Hz frame)\n";
    positions = tissue.positions_mm();
  }
  // Written in the input's units (a mesh in cm comes back in cm), the input's vertex order.
  std::vector<Eigen::Vector3f> positions_in_input_units = positions;
  const float to_input = static_cast<float>(1.0 / mesh_report.scale_to_mm);
  if (to_input != 1.f)
    for (auto& p : positions_in_input_units) p *= to_input;
  SaveObj(positions_in_input_units, model.rest().triangles, out);
  double max_mm = 0;
  for (int v = 0; v < model.rest().VertexCount(); ++v)
    max_mm = std::max(max_mm, static_cast<double>((positions[v] - model.rest().positions_mm[v]).norm()));
  std::cout << "wrote " << out << " (" << mode << ", in " << MeshUnitsName(mesh_report.units_detected)
            << " as the input, largest displacement " << max_mm << " mm)\n";
  return 0;
}

FACECAP_COMMAND({"face", "deform a face by its muscle rig (an expression or muscle values) and write an OBJ",
                 "usage: facecap face [--mesh M.obj] [--rig R.json]\n"
                 "                    [--expression NAME [--intensity X] [--expressions E.json]\n"
                 "                     | --set muscle=value ...] [--mode geometric|physical]\n"
                 "                    [--frames N] --out OUT.obj\n"
                 "Defaults: the default face, its rig and the six universal expressions (joy, sadness,\n"
                 "anger, fear, disgust, surprise). --set may repeat; values are contractions (0..1) and\n"
                 "the jaw angle in rad; out-of-range values are clamped (with a note). Physical mode\n"
                 "settles the layered tissue for up to N 60 Hz frames (default 300). The output keeps\n"
                 "the input's vertex order.\n",
                 Run});

}  // namespace
}  // namespace facecap::app
