// facecap make-target: writes a printable calibration target at exact scale (PNG 300 dpi or SVG).
#include <cstdio>

#include "app/command.h"
#include "facecap/calib/printable_target.h"
#include "facecap/core/error.h"

namespace facecap::app {
namespace {

int Run(const std::vector<std::string>& argv) {
  Args args(argv, {"pattern", "out", "dpi"}, {});
  const PlanarTarget target = ParseTargetSpec(args.Get("pattern", "circles30"));
  const std::string out = args.Require("out");
  const double dpi = args.GetDouble("dpi", 300, 10, 2400);
  calib::WritePrintableTarget(target, out, dpi);
  std::printf("%s: %s, %.1f x %.1f mm; print at 100%% scale\n", out.c_str(), target.spec.c_str(), target.width_mm,
              target.height_mm);
  return 0;
}

FACECAP_COMMAND({"make-target", "write a printable calibration target (PNG at 300 dpi or SVG in mm)",
                 "facecap make-target --pattern circles30|chessboard:NXxNY:SQUARE_MM|acircles:NXxNY:MM\n"
                 "                    --out FILE.png|FILE.svg [--dpi 300]\n"
                 "    The PNG stores its dpi; the SVG has its size in millimetres. Print at 100% scale and\n"
                 "    check one pitch with a ruler.",
                 Run});

}  // namespace
}  // namespace facecap::app
