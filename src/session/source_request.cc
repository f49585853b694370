#include "facecap/session/source_request.h"
#include "facecap/core/assets.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <random>

#include "facecap/capture/marker_layout.h"
#include "facecap/capture/source_spec.h"
#include "facecap/capture/synthetic_source.h"
#include "facecap/capture/test_head_mesh.h"
#include "facecap/core/error.h"
#include "facecap/core/mesh_io.h"
#include "facecap/face/default_rig.h"
#include "facecap/face/face_model.h"
#include "facecap/face/landmarks.h"
#include "facecap/session/synthetic_target_source.h"

namespace facecap::session {
namespace {

namespace fs = std::filesystem;

std::string Asset(const std::string& rel) { return AssetPath(rel); }

PlaybackOptions Playback(const SourceRequest& r) {
  PlaybackOptions p;
  p.loop = r.loop;
  p.rate = r.recorded_rate ? PlaybackRate::kRecorded : PlaybackRate::kAsFastAsPossible;
  return p;
}

// The synthetic subject as `facecap synth` builds it: default face, its 12 markers, and a known
// muscle performance (each DOF on its own raised cosine) when the face's landmarks are present.
BuiltSource MakeSyntheticSubject(const SourceRequest& r) {
  const std::string mesh_path = Asset("faces/default_face.obj");
  const bool have_face = fs::exists(mesh_path);
  Mesh mesh = have_face ? LoadMesh(mesh_path, {MeshUnits::kMillimetres}) : MakeTestHead();
  const std::string layout = Asset("markers/default_12.json");
  std::vector<MarkerSpec> markers =
      have_face && fs::exists(layout) ? LoadMarkerLayout(layout) : DefaultMarkerLayoutFor(mesh);
  SnapMarkersToMesh(mesh, &markers);

  DeformationFn deformation;
  const std::string landmarks_path = Asset("faces/default_face_landmarks.json");
  bool performing = false;
  if (r.muscles && have_face && fs::exists(landmarks_path)) {
    auto model =
        std::make_shared<face::FaceModel>(mesh, face::MakeDefaultRig(mesh, face::LoadLandmarks(landmarks_path)));
    std::mt19937_64 rng(static_cast<uint64_t>(r.seed) * 31 + 7);
    std::uniform_real_distribution<double> f(0.2, 0.6), p(0, 2 * M_PI);
    std::vector<double> freq_hz, phase_rad;
    for (int k = 0; k < model->DofCount(); ++k) {
      freq_hz.push_back(f(rng));
      phase_rad.push_back(p(rng));
    }
    deformation = [model, freq_hz, phase_rad](int64_t, double t) {
      Deformation d;
      d.contractions.resize(model->DofCount());
      for (int k = 0; k < model->DofCount(); ++k) {
        const double s = 0.5 - 0.5 * std::cos(2 * M_PI * freq_hz[k] * t + phase_rad[k]);
        const double lo = model->DofMin(k), hi = model->DofMax(k);
        const double rest = std::clamp(0.0, lo, hi);
        d.contractions[k] = rest + 0.6 * s * ((hi > rest ? hi : lo) - rest);
      }
      model->DeformGeometric(d.contractions, &d.positions_mm);
      return d;
    };
    performing = true;
  }

  SyntheticOptions options;
  options.seed = static_cast<uint64_t>(std::max(0, r.seed));
  options.noise_sigma = r.noise_sigma;
  options.rate_hz = 15;  // the CPU renderer's pace on a laptop; timestamps follow it
  if (r.occluder) {
    options.occluder.enabled = true;
    options.occluder.first_frame = r.frames / 4;
    options.occluder.last_frame = std::max(r.frames / 4 + 1, r.frames / 2);
  }
  auto subject = std::make_shared<const SyntheticSubject>(std::move(mesh), std::move(markers), options,
                                                          DefaultHeadMotion, deformation);
  auto source = std::make_unique<SyntheticSource>(subject, std::max(1, r.frames), Playback(r));
  SyntheticSource* raw = source.get();
  BuiltSource built;
  built.playback = raw;
  built.truth_rig = subject->rig();
  built.label = "Synthetic subject, seed " + std::to_string(r.seed) + (performing ? ", muscles" : ", rigid") +
                (r.occluder ? ", hand occluder" : "");
  built.session = std::make_unique<CaptureSession>(std::move(source));
  built.session->set_truth_provider([raw](const StereoFrame&) { return SyntheticTruthToJson(raw->LastTruth()); });
  return built;
}

}  // namespace

BuiltSource MakeSource(const SourceRequest& r) {
  BuiltSource built;
  switch (r.choice) {
    case SourceChoice::kSyntheticSubject: return MakeSyntheticSubject(r);
    case SourceChoice::kSyntheticTarget: {
      SyntheticTargetOptions options;
      options.target_spec = r.target_spec;
      options.seed = static_cast<uint64_t>(std::max(0, r.seed));
      options.noise_sigma = r.noise_sigma;
      options.hold_frames = r.target_hold_frames;
      options.move_frames = r.target_move_frames;
      auto source = std::make_unique<SyntheticTargetSource>(options, Playback(r));
      built.playback = source.get();
      built.truth_rig = source->rig();
      built.label = "Synthetic target " + r.target_spec + ", seed " + std::to_string(r.seed);
      built.session = std::make_unique<CaptureSession>(std::move(source));
      return built;
    }
    case SourceChoice::kDevices: {
      if (r.device_spec.empty())
        throw Error("no camera pair chosen (none found: plug in two cameras and press Refresh)");
      SourceSpecOptions options;
      options.width_px = r.width_px;
      options.height_px = r.height_px;
      options.rate_hz = r.rate_hz;
      built.session = std::make_unique<CaptureSession>(MakeSourceFromSpec(r.device_spec, options));
      built.label = "Cameras " + r.device_spec;
      return built;
    }
    case SourceChoice::kTake:
    case SourceChoice::kFiles: {
      std::string spec;
      if (r.choice == SourceChoice::kTake) {
        if (r.take_dir.empty()) throw Error("choose a take folder first");
        if (!fs::exists(fs::path(r.take_dir) / "take.json"))
          throw Error(r.take_dir + ": not a take folder (no take.json)");
        spec = "take:" + r.take_dir;
      } else {
        if (r.left_path.empty() || r.right_path.empty()) throw Error("choose both the left and the right file");
        spec = "files:" + r.left_path + "," + r.right_path;
      }
      SourceSpecOptions options;
      options.playback = Playback(r);
      options.rate_hz = r.rate_hz;
      std::unique_ptr<StereoSource> source = MakeSourceFromSpec(spec, options);
      built.playback = dynamic_cast<PlaybackSource*>(source.get());
      built.label =
          r.choice == SourceChoice::kTake ? "Take " + r.take_dir : "Files " + r.left_path + " | " + r.right_path;
      built.session = std::make_unique<CaptureSession>(std::move(source));
      return built;
    }
  }
  throw Error("unknown source choice");
}

SourceRequest ParseSourceRequest(const std::string& spec) {
  SourceRequest r;
  const size_t colon = spec.find(':');
  const std::string kind = spec.substr(0, colon);
  const std::string rest = colon == std::string::npos ? "" : spec.substr(colon + 1);
  auto seed = [&](const std::string& text) {
    if (text.empty()) return 1;
    // Whole text, no wrap (issue 15): "12abc" or 2^40 is refused, not seed 12 or a wrapped seed.
    const bool digits = text.find_first_not_of("0123456789") == std::string::npos;
    if (!digits || text.size() > 9) throw Error("--source " + spec + ": the seed must be a whole number 0..999999999");
    return std::stoi(text);
  };
  if (kind == "synth" || kind == "synth-occluded") {
    r.choice = SourceChoice::kSyntheticSubject;
    r.seed = seed(rest);
    r.occluder = kind == "synth-occluded";
  } else if (kind == "synth-target") {
    r.choice = SourceChoice::kSyntheticTarget;
    if (!rest.empty()) r.target_spec = rest;
  } else if (kind == "take") {
    r.choice = SourceChoice::kTake;
    r.take_dir = rest;
  } else if (kind == "files") {
    r.choice = SourceChoice::kFiles;
    const size_t comma = rest.find(',');
    if (comma == std::string::npos) throw Error("--source files:L,R needs two paths separated by a comma");
    r.left_path = rest.substr(0, comma);
    r.right_path = rest.substr(comma + 1);
  } else if (kind == "uvc" || kind == "dc1394") {
    r.choice = SourceChoice::kDevices;
    r.device_spec = spec;
  } else {
    throw Error("--source '" + spec +
                "': unknown source; expected synth[:SEED], synth-occluded[:SEED], synth-target[:TARGET], "
                "take:DIR, files:L,R, uvc:L,R or dc1394[:GUIDL,GUIDR]");
  }
  return r;
}

}  // namespace facecap::session
