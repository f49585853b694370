// facecap: the studio (no arguments, or studio options) and the command-line tool (subcommands).
#include <csignal>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <new>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "app/command.h"
#include "facecap/core/error.h"
#ifdef FACECAP_WITH_STUDIO
#include "app/studio/studio.h"
#endif

namespace {

void PrintHelp() {
  std::printf(
      "facecap: stereo webcam face performance capture\n\n"
      "Usage:\n"
      "  facecap [studio options]             the studio\n"
      "  facecap <command> [options]          a command-line tool; facecap <command> --help\n\n"
      "Studio options:\n"
      "  --mesh FILE             open this mesh instead of the default face (a .glb with blendshapes, or\n"
      "                          an OBJ with a NAME_shapes folder beside it, opens as a character)\n"
      "  --step NAME             start at Capture, Calibrate, Track, Face, Map, Perform or Export\n"
      "  --source SPEC           open a source: synth[:SEED], synth-occluded, synth-target[:TARGET],\n"
      "                          uvc:0,1, dc1394[:GUID,GUID], take:DIR, files:LEFT,RIGHT\n"
      "  --markers FILE|synth|live   marker take for the Map and Perform steps\n"
      "  --setup FILE            load a setup file (rig, colours, template, mapping, IK settings)\n"
      "  --expression NAME       show an expression on the face (joy, sadness, anger, fear, ...)\n"
      "  --calibrate-demo        the calibration wizard captures views by itself and solves\n"
      "  --fit-actor             fit the rig to the marker take (a range-of-motion take; Perform's Actor fit)\n"
      "  --perform-frame N       process the marker take, show recorded frame N\n"
      "  --perform-run           stream the take (or the live tracker) through the Perform worker\n"
      "  --stream osc://HOST:PORT   stream every performed frame over OSC/UDP (the Perform step's Stream)\n"
      "  --stream-format vmc|facecap   VMC \"perfect sync\" (default) or facecap's own address space\n"
      "  --export DIR            export every kind once performed\n"
      "  --track-mask off|overlay|only   the Track step's colour mask view\n"
      "  --screenshot OUT.png [--frames N] [--seconds S] [--size WxH]\n"
      "                          render, write the window to a PNG and exit (works under xvfb-run)\n\n"
      "Commands:\n");
  for (const auto& [name, command] : facecap::app::CommandRegistry())
    std::printf("  %-14s %s\n", name.c_str(), command.summary.c_str());
}

// Runs the command line; every exception becomes one message saying what failed and where.
int RunMain(const std::vector<std::string>& args) {
  if (!args.empty() && (args[0] == "--help" || args[0] == "-h" || args[0] == "help")) {
    PrintHelp();
    return 0;
  }
  if (!args.empty() && args[0].rfind("--", 0) != 0) {
    auto& registry = facecap::app::CommandRegistry();
    auto it = registry.find(args[0]);
    if (it == registry.end()) {
      std::fprintf(stderr, "facecap: unknown command '%s' (facecap --help lists them)\n", args[0].c_str());
      return 2;
    }
    std::vector<std::string> rest(args.begin() + 1, args.end());
    for (const auto& a : rest) {
      if (a == "--help" || a == "-h") {
        std::printf("%s\n", it->second.usage.c_str());
        return 0;
      }
    }
    return it->second.run(rest);
  }
#ifdef FACECAP_WITH_STUDIO
  return facecap::app::RunStudio(facecap::app::ParseStudioOptions(args));
#else
  std::fprintf(stderr,
               "facecap: this build has no studio (FACECAP_BUILD_STUDIO=OFF); "
               "facecap --help lists the commands\n");
  return 2;
#endif
}

}  // namespace

int main(int argc, char** argv) {
  // A file-size limit (ulimit -f) fails a write with EFBIG, reported like a full disk, instead of
  // killing the process half way through a file.
  std::signal(SIGXFSZ, SIG_IGN);
  std::vector<std::string> args(argv + 1, argv + argc);
  const std::string where = args.empty() || args[0].rfind("--", 0) == 0 ? "facecap" : "facecap " + args[0];
  try {
    return RunMain(args);
  } catch (const facecap::Error& e) {
    std::fprintf(stderr, "%s: error: %s\n", where.c_str(), e.what());
  } catch (const cv::Exception& e) {
    // OpenCV refuses an input it cannot process (an image too small or of the wrong type).
    std::fprintf(stderr,
                 "%s: error: OpenCV could not process an input in %s: %s (check the image sizes and "
                 "types of the inputs)\n",
                 where.c_str(), e.func.empty() ? "?" : e.func.c_str(), e.err.c_str());
  } catch (const std::bad_alloc&) {
    std::fprintf(stderr,
                 "%s: error: out of memory: an input asks for more memory than this machine has "
                 "(a file whose sizes or counts are too large, or a take too long for the options given)\n",
                 where.c_str());
  } catch (const std::filesystem::filesystem_error& e) {
    std::fprintf(stderr, "%s: error: %s\n", where.c_str(), e.what());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s: internal error: %s\n", where.c_str(), e.what());
  }
  return 1;
}
