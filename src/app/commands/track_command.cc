// `facecap track`: runs the marker tracker over a recorded take (no window) and writes the
// per-frame, per-marker CSV, and optionally C3D and TRC files (issue 6). The tracker is the
// session's (UseRig, UseColourPreset, UseTrackingLayout, SetTrackerOptions, TrackTake): built as
// the studio's Track step builds it, run over every frame.
#include <cstdio>
#include <filesystem>
#include <memory>

#include "app/command.h"
#include "facecap/calib/rig_file.h"
#include "facecap/capture/image_sequence_source.h"
#include "facecap/capture/video_pair_source.h"
#include "facecap/core/error.h"
#include "facecap/io/c3d_writer.h"
#include "facecap/io/marker_csv.h"
#include "facecap/io/trc_writer.h"
#include "facecap/session/session.h"
#include "facecap/tracking/marker_tracker.h"

namespace facecap::app {
namespace {

const char* kUsage =
    "facecap track --rig RIG.yml --left GLOB|VIDEO --right GLOB|VIDEO --out MARKERS.csv [options]\n"
    "  Tracks the coloured markers of a stereo take and writes one CSV row per marker per frame:\n"
    "  frame,time_s,marker,x_mm,y_mm,z_mm,status,... (3D in the left camera frame, mm;\n"
    "  status tracked|carried|lost).\n"
    "  --rig RIG.yml              calibrated stereo rig (facecap calibrate)\n"
    "  --left, --right            image patterns (\"left/*.png\", \"left/%06d.png\") or video files\n"
    "  --colour NAME|FILE         sticker colour preset (blue, green, red, yellow) or a trained\n"
    "                             predicate JSON (default blue)\n"
    "  --layout FILE              marker layout JSON (default assets/markers/default_12.json)\n"
    "  --filter centred|oneeuro|mean3|none  temporal filter (default centred: a zero-phase local\n"
    "                             quadratic over +-3 frames of the recorded take; oneeuro is the live\n"
    "                             default; mean3 the paper's), on head-frame positions and the head\n"
    "                             pose; the raw triangulation is kept in the CSV (raw_x_mm ...)\n"
    "  --paper                    the paper's configuration: labels per view only, the filter (mean3\n"
    "                             unless --filter says otherwise) on camera-frame positions\n"
    "  --head-frame rigid|paper   head frame: rigid fit of all anchors (default) or the paper's\n"
    "                             four-anchor construction\n"
    "  --colour-adaptation on|off follow changing light (exposure, a colour cast) from the tracked\n"
    "                             stickers and the skin around them (default on; off with --paper)\n"
    "  --neutral-frames N         frames averaged into the neutral reference (default 30)\n"
    "  --fps HZ                   frame rate of image sequences (default 30)\n"
    "  --c3d OUT.c3d              also write C3D (residual = reprojection error, px)\n"
    "  --trc OUT.trc              also write TRC (OpenSim)\n"
    "  --quiet                    no per-marker summary\n";

bool IsVideo(const std::string& path) {
  const std::string ext = std::filesystem::path(path).extension().string();
  for (const char* v : {".avi", ".mp4", ".mkv", ".mov", ".webm", ".m4v"})
    if (ext == v) return true;
  return false;
}

int Run(const std::vector<std::string>& argv) {
  Args args(argv,
            {"rig", "left", "right", "colour", "layout", "filter", "head-frame", "neutral-frames", "fps", "out", "c3d",
             "trc", "colour-adaptation"},
            {"quiet", "paper"});
  const calib::RigFile rig = calib::LoadRig(args.Require("rig"));
  const std::string left = args.Require("left"), right = args.Require("right");
  const std::string out_csv = args.Require("out");
  session::Session session;
  session.log().SetEcho(false);  // the command prints its own messages
  session.UseRig(rig.rig, args.Get("rig"));
  if (const session::Status st = session.UseColourPreset(args.Get("colour", "blue")); !st.ok) throw Error(st.message);
  if (const session::Status st = session.UseTrackingLayout(args.Get("layout")); !st.ok) throw Error(st.message);
  const MarkerLayout& layout = session.tracking().layout;
  TrackerOptions options = args.Has("paper") ? TrackerOptions::Paper() : TrackerOptions{};
  options.filter.kind = FilterKindFromName(args.Get("filter", args.Has("paper") ? "mean3" : "centred"));
  options.head.method = HeadFrameMethodFromName(args.Get("head-frame", "rigid"));
  if (args.Has("colour-adaptation")) {
    const std::string a = args.Get("colour-adaptation");
    if (a != "on" && a != "off") throw Error("--colour-adaptation must be on or off, not '" + a + "'");
    options.colour_adaptation.enabled = a == "on";
  }
  options.neutral_frames = args.GetInt("neutral-frames", options.neutral_frames, 1, 1000000);
  if (options.neutral_frames < 1) throw Error("--neutral-frames must be >= 1");
  const double fps = args.GetDouble("fps", 30.0, 0.01, 10000.0);
  if (!(fps > 0)) throw Error("--fps must be positive");
  session.SetTrackerOptions(options);

  std::shared_ptr<StereoSource> source;
  if (IsVideo(left) != IsVideo(right)) throw Error("--left and --right must both be videos or both image patterns");
  if (IsVideo(left))
    source = std::make_shared<VideoPairSource>(left, right);
  else
    source = std::make_shared<ImageSequenceSource>(left, right, fps);
  auto take = std::make_shared<session::TrackedTake>();
  const session::JobHandle job = session.TrackTake(source, fps, take);
  session.Wait(job);
  for (const auto& [frame, warning] : take->warnings)
    std::fprintf(stderr, "frame %lld: %s\n", static_cast<long long>(frame), warning.c_str());
  job.RethrowIfFailed();
  if (take->unreadable_frames > 0)
    std::fprintf(stderr, "facecap track: warning: %lld unreadable frames were skipped (their markers are lost)\n",
                 static_cast<long long>(take->unreadable_frames));
  const std::vector<TrackedFrame>& frames = take->frames;
  const double rate = take->rate_hz;
  const int64_t first_init = take->first_initialised;
  MarkerCsvWriter csv(out_csv, layout.Names());
  for (const TrackedFrame& f : frames) csv.Write(f);
  csv.Close();
  const MarkerTrajectories traj = TrajectoriesFromTrackedFrames(layout.Names(), frames, rate);
  if (args.Has("c3d")) WriteC3d(args.Get("c3d"), traj);
  if (args.Has("trc")) WriteTrc(args.Get("trc"), traj);

  if (!args.Has("quiet")) {
    std::printf("%zu frames at %.3g Hz; template initialised at frame %lld\n", frames.size(), rate,
                static_cast<long long>(first_init));
    std::printf("%-16s %8s %8s %8s %7s\n", "marker", "tracked", "carried", "lost", "gap %");
    for (int i = 0; i < layout.size(); ++i) {
      const MarkerStats& s = take->stats[i];
      std::printf("%-16s %8lld %8lld %8lld %7.2f\n", layout.markers[i].name.c_str(), static_cast<long long>(s.tracked),
                  static_cast<long long>(s.carried), static_cast<long long>(s.lost), s.GapPercent());
    }
    // The light the colour predicate followed and the separability it kept (issue 11).
    Eigen::Vector3d low = Eigen::Vector3d::Constant(1e9), high = Eigen::Vector3d::Constant(-1e9);
    double worst_ratio = 0;
    for (const TrackedFrame& f : frames) {
      if (!f.template_initialised) continue;
      low = low.cwiseMin(f.light_gain_bgr);
      high = high.cwiseMax(f.light_gain_bgr);
      if (f.colour_score_ratio > 0 && (worst_ratio == 0 || f.colour_score_ratio < worst_ratio))
        worst_ratio = f.colour_score_ratio;
    }
    if (high.x() > 0) {
      std::printf("colour: light B %.2f-%.2f, G %.2f-%.2f, R %.2f-%.2f of the first frames' (%s)", low.x(), high.x(),
                  low.y(), high.y(), low.z(), high.z(), options.colour_adaptation.enabled ? "adapted" : "not adapted");
      if (worst_ratio > 0)
        std::printf("; stickers' predicate score at least %.0f %% of its level at the start\n", 100 * worst_ratio);
      else
        std::printf("; the take is too short to measure the stickers' separability\n");
    }
  }
  if (first_init < 0) {
    // Every non-zero exit says why: no frame showed the whole layout in both views.
    const std::string doubts = calib::RigDoubts(rig.rig);
    std::fprintf(stderr,
                 "facecap track: error: the marker template was never initialised: none of the %zu frames "
                 "showed all %d markers of the layout in both views (check --colour, --layout and the rig%s%s)\n",
                 frames.size(), layout.size(), doubts.empty() ? "" : ": ", doubts.c_str());
    return 2;
  }
  return 0;
}

FACECAP_COMMAND({"track", "track the markers of a stereo take into CSV / C3D / TRC", kUsage, Run});

}  // namespace
}  // namespace facecap::app
