// `facecap colour-preset`: regenerates a sticker colour preset (assets/colours/NAME.json) from the
// synthetic samples of facecap/tracking/colour_presets.h and prints how separable they were.
#include <cstdio>

#include "app/command.h"
#include "facecap/tracking/colour_presets.h"

namespace facecap::app {
namespace {

int Run(const std::vector<std::string>& argv) {
  Args args(argv, {"colour", "out"}, {});
  const StickerColour colour = StickerColourFromName(args.Require("colour"));
  ColourSeparability sep;
  const ColourPredicate pred = TrainPresetPredicate(colour, &sep);
  pred.Save(args.Require("out"));
  std::printf("%s: recall %.4f, false positives %.5f, precision %.4f, Bhattacharyya %.4f\n", StickerColourName(colour),
              sep.recall, sep.false_positive_rate, sep.precision, sep.bhattacharyya);
  return 0;
}

FACECAP_COMMAND({"colour-preset", "regenerate a sticker colour preset from synthetic samples",
                 "facecap colour-preset --colour blue|green|red|yellow --out FILE.json\n"
                 "  Trains the colour predicate from synthetic sticker and face/background samples\n"
                 "  under varied light and writes it (the presets in assets/colours/).",
                 Run});

}  // namespace
}  // namespace facecap::app
