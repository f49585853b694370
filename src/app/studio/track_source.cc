// --source SPEC: a capture source opened when the studio starts, so the Track step (and its
// screenshots and tests) has live frames before the Capture step is used. The synthetic subject's
// truth rig and a take's recorded rig are remembered for the tracker.
#include <filesystem>

#include "app/studio/studio_state.h"
#include "facecap/capture/marker_layout.h"
#include "facecap/capture/source_spec.h"
#include "facecap/capture/synthetic_source.h"
#include "facecap/capture/take_format.h"
#include "facecap/capture/test_head_mesh.h"
#include "facecap/core/mesh_io.h"

namespace facecap::app {
namespace {

std::unique_ptr<StereoSource> MakeSyntheticSource(bool occlude, Studio& studio) {
  const std::string face = std::string(FACECAP_SOURCE_DIR) + "/assets/faces/default_face.obj";
  const std::string layout = std::string(FACECAP_SOURCE_DIR) + "/assets/markers/default_12.json";
  const bool have_face = std::filesystem::exists(face);
  Mesh mesh = have_face ? LoadMesh(face, {MeshUnits::kMillimetres}) : MakeTestHead();
  std::vector<MarkerSpec> markers = have_face ? LoadMarkerLayout(layout) : DefaultMarkerLayoutFor(mesh);
  SyntheticOptions options;
  const int64_t frames = 300;  // 10 s at 30 Hz, looping
  if (occlude) {
    options.occluder.enabled = true;
    options.occluder.first_frame = 60;
    options.occluder.last_frame = 75;
  }
  auto subject = std::make_shared<const SyntheticSubject>(std::move(mesh), std::move(markers), options);
  studio.track.source_rig = subject->rig();
  studio.track.source_rig_description = "the synthetic subject's truth rig";
  PlaybackOptions playback;
  playback.loop = true;
  playback.rate = PlaybackRate::kRecorded;
  return std::make_unique<SyntheticSource>(subject, frames, playback);
}

}  // namespace

void OpenStartupSource(Studio& studio, const std::string& spec) {
  try {
    std::unique_ptr<StereoSource> source;
    if (spec == "synth" || spec == "synth:occlude") {
      source = MakeSyntheticSource(spec == "synth:occlude", studio);
    } else {
      SourceSpecOptions options;
      options.playback.loop = true;
      options.playback.rate = PlaybackRate::kRecorded;
      source = MakeSourceFromSpec(spec, options);
      if (spec.rfind("take:", 0) == 0) {
        const TakeMetadata meta = ReadTakeMetadata(spec.substr(5));
        if (meta.rig) {
          studio.track.source_rig = *meta.rig;
          studio.track.source_rig_description = "the rig recorded with the take";
        }
      }
    }
    studio.source = std::make_unique<CaptureSession>(std::move(source));
    studio.source->Start();
    studio.log.Info("source " + spec + " opened");
  } catch (const std::exception& e) {
    studio.log.Error("--source " + spec + ": " + e.what());
  }
}

}  // namespace facecap::app
