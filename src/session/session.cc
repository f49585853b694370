// The Session's parts that every step shares: source, rig, tracked markers, mesh, face model and
// pose; the mapping, performing and export operations are in session_mapping.cc and
// session_perform.cc.
#include "facecap/session/session.h"

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <thread>

#include "facecap/capture/playback_source.h"
#include "facecap/core/assets.h"
#include "facecap/core/error.h"
#include "facecap/perform/face_loading.h"
#include "facecap/perform/rig_transfer.h"

namespace facecap::session {
namespace {

namespace fs = std::filesystem;

std::string FileName(const std::string& path) { return fs::path(path).filename().string(); }

// The face model and what comes with it, built on a worker.
struct BuiltModel {
  std::shared_ptr<const face::FaceModel> model;
  std::vector<face::Expression> expressions;
  std::string error;  // the rig could not be built (the mesh stays)
};

BuiltModel BuildModel(const Mesh& mesh, const face::MuscleRig& rig) {
  BuiltModel b;
  b.model = std::make_shared<face::FaceModel>(mesh, rig);
  b.expressions = face::LoadExpressions(AssetPath("expressions/universal.json"));
  return b;
}

// A take records the calibrated rig, or else the rig that rendered a synthetic source.
TakeMetadata RecordingMetadata(const std::optional<StereoRig>& calibrated, const std::optional<StereoRig>& truth) {
  TakeMetadata metadata;
  metadata.rig = calibrated ? calibrated : truth;
  return metadata;
}

}  // namespace

std::string DefaultFacePath() { return AssetPath("faces/default_face.obj"); }

bool IsDefaultFace(const std::string& mesh_path) {
  std::error_code ec;
  return !mesh_path.empty() && fs::equivalent(mesh_path, DefaultFacePath(), ec);
}

std::string RigPathForMesh(const std::string& mesh_path) {
  if (IsDefaultFace(mesh_path)) return AssetPath("rigs/default_rig.json");
  const fs::path p(mesh_path);
  return (p.parent_path() / (p.stem().string() + "_rig.json")).string();
}

Session::Session() = default;

Session::~Session() {
  CloseSource();                   // no more frames from the capture thread
  live_feed_->Attach(nullptr, 0);  // a tracker thread may still push: it must not reach the worker
  tracking_.worker.reset();
  run_.worker.reset();
}

void Session::Poll() {
  jobs_.Poll();
  PollTracking();
  PollRun();
  PollStream();
}

bool Session::Wait(const JobHandle& handle) {
  while (handle.running()) {
    Poll();
    if (handle.running()) std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  Poll();
  return handle.ok();
}

void Session::WaitOrThrow(const JobHandle& handle) {
  Wait(handle);
  handle.RethrowIfFailed();
}

// --- Source and rig ---

JobHandle Session::OpenSource(const SourceRequest& request) {
  auto built = std::make_shared<BuiltSource>();
  return jobs_.Submit(
      "Open source", [built, request](JobContext&) { *built = MakeSource(request); },
      [this, built, record = request.record_from_start] {
        CloseSource();
        source_.capture = std::move(built->session);
        source_.playback = built->playback;
        source_.truth_rig = built->truth_rig;
        source_.label = built->label;
        ++source_.revision;
        frame_tap_->Reset();  // a new clock to learn
        source_.capture->set_frame_callback([tap = frame_tap_](const StereoFrame& f) { tap->Deliver(f); });
        if (record) {
          source_.capture->RecordFromStart(*record, RecordingMetadata(rig_.rig, source_.truth_rig));
          source_.recording_dir = record->directory;
        }
        source_.capture->Start();
        log_.Info("opened " + source_.label + (record ? ", recording to " + record->directory : ""));
      });
}

Status Session::StartRecording(const TakeWriterOptions& options) {
  const auto refuse = [this](const std::string& why) {
    log_.Error("cannot record: " + why);
    return Status{false, why};
  };
  if (!source_.capture || source_.capture->Stats().state != SessionState::kRunning)
    return refuse("open a running source first");
  if (!source_.recording_dir.empty()) {
    if (source_.capture->Stats().recording) return refuse("already recording to " + source_.recording_dir);
    StopRecording();  // its writer stopped on its own (failed): finish that take first
  }
  try {
    source_.capture->StartRecording(options, RecordingMetadata(rig_.rig, source_.truth_rig));
  } catch (const std::exception& e) {
    return refuse(e.what());
  }
  source_.recording_dir = options.directory;
  ++source_.revision;
  log_.Info("recording to " + options.directory);
  return {true, "recording to " + options.directory};
}

TakeWriterStats Session::StopRecording() {
  if (!source_.capture || source_.recording_dir.empty()) return {};
  source_.last_take = source_.capture->StopRecording();
  source_.last_take_dir = source_.recording_dir;
  source_.recording_dir.clear();
  ++source_.revision;
  const TakeWriterStats& w = source_.last_take;
  log_.Info("take " + source_.last_take_dir + ": " + std::to_string(w.frames_written) + " frames, " +
            std::to_string(w.frames_dropped) + " dropped" + (w.failed ? "; " + w.error : ""));
  return w;
}

void Session::CloseSource() {
  if (!source_.capture) return;
  StopRecording();
  source_.capture->Stop();
  source_.capture.reset();
  source_.playback = nullptr;
  source_.truth_rig.reset();
  source_.label.clear();
  ++source_.revision;
}

JobHandle Session::Calibrate(std::vector<calib::StereoObservation> views, const PlanarTarget& target,
                             cv::Size image_size, const calib::StereoCalibrationOptions& options) {
  const std::string name =
      "Calibrate (" + calib::MethodName(options.method) + ", " + std::to_string(views.size()) + " views)";
  // Fewer than options.min_views usable views: the solve says how many were usable and why not.
  if (views.empty()) return jobs_.Finished(name, "no views of the target");
  auto result = std::make_shared<calib::StereoCalibrationResult>();
  return jobs_.Submit(
      name,
      [views = std::move(views), target, image_size, options, result](JobContext& context) {
        context.SetStage("starting");
        *result = calib::CalibrateStereo(views, target, image_size, options, [&](double f, const std::string& stage) {
          context.progress = static_cast<float>(f);
          context.SetStage(stage);
          return !context.cancelled;
        });
        result->rig.target = target.spec;
      },
      [this, result] {
        calibration_.result = std::move(*result);
        ++calibration_.revision;
        const calib::RigErrors& e = calibration_.result->rig.errors;
        char text[256];
        std::snprintf(
            text, sizeof(text),
            "calibrated (%s, %d views): RMS left %.3f px, right %.3f px, epipolar %.3f px, target %.3f +- %.3f mm",
            calibration_.result->rig.method.c_str(), e.views_used, e.left_rms_px, e.right_rms_px, e.epipolar_rms_px,
            e.target_error_mean_mm, e.target_error_std_mm);
        log_.Info(text);
      });
}

void Session::UseRig(const StereoRig& rig, const std::string& path) {
  rig_.rig = rig;
  rig_.path = path;
  ++rig_.revision;
}

ColourPredicate Session::ColourInUse() const {
  if (colour_.predicate) return *colour_.predicate;
  ColourPredicate p = ColourPredicate::LoadPresetOrFile("blue");
  if (p.name().empty()) p.set_name("blue");
  return p;
}

Status Session::UseColourPreset(const std::string& name_or_path) {
  try {
    ColourPredicate p = ColourPredicate::LoadPresetOrFile(name_or_path);
    if (p.name().empty()) p.set_name(name_or_path);
    colour_.predicate = std::move(p);
  } catch (const std::exception& e) {
    log_.Error(e.what());
    return {false, e.what()};
  }
  ++colour_.revision;
  return {true, "colour predicate: " + colour_.predicate->name()};
}

Status Session::UseTrainedColour() {
  if (!colour_.trained) return {false, "no colour predicate has been trained yet"};
  colour_.predicate = colour_.trained;
  ++colour_.revision;
  return {true, "colour predicate: trained"};
}

JobHandle Session::TrainColour(std::vector<cv::Vec3b> positive, std::vector<cv::Vec3b> negative) {
  const std::string name = "Train colour predicate";
  if (positive.empty() || negative.empty())
    return jobs_.Finished(name, "brush both marker and background samples first");
  struct Trained {
    ColourPredicate predicate;
    ColourSeparability separability;
  };
  auto result = std::make_shared<Trained>();
  return jobs_.Submit(
      name,
      [positive = std::move(positive), negative = std::move(negative), result](JobContext&) {
        result->predicate = ColourPredicate::Train(positive, negative, {}, &result->separability);
        result->predicate.set_name("trained");
      },
      [this, result] {
        colour_.trained = result->predicate;
        colour_.trained_separability = result->separability;
        colour_.predicate = result->predicate;
        ++colour_.revision;
        const ColourSeparability& s = result->separability;
        char text[200];
        std::snprintf(text, sizeof(text),
                      "colour predicate trained on %d + %d samples: recall %.1f %%, false positives %.2f %%, "
                      "overlap %.3f",
                      s.positive_count, s.negative_count, 100 * s.recall, 100 * s.false_positive_rate, s.bhattacharyya);
        log_.Info(text);
      });
}

void Session::PublishTrackedMarkers(TrackedMarkers markers) {
  markers_ = std::move(markers);
  if (!markers_.HasNeutral()) return;
  // The first neutral: map it when no take is loaded (the user can switch back).
  if (mapping_.source == MarkerSource::kTake && !mapping_.take && mapping_.names.empty()) {
    mapping_.source = MarkerSource::kLive;
    log_.Info("Map: using the Track step's neutral markers (live)");
  }
  if (mapping_.source == MarkerSource::kLive)
    AdoptMarkers(markers_.names, markers_.anchors, markers_.neutral_in_head_mm);
}

void Session::ClearTrackedMarkers() { markers_ = TrackedMarkers{}; }

// --- Mesh and face model ---

JobHandle Session::LoadMesh(const std::string& path, const MeshLoadOptions& options) {
  struct Loaded {
    Mesh rest;
    MeshLoadReport report;
    BuiltModel built;
    bool has_rig = false;
  };
  auto loaded = std::make_shared<Loaded>();
  const std::string rig_path = RigPathForMesh(path);
  return jobs_.Submit(
      "Open mesh " + FileName(path),
      [loaded, path, options, rig_path](JobContext& context) {
        loaded->rest = facecap::LoadMesh(path, options, &loaded->report);
        context.progress = 0.4f;
        loaded->has_rig = fs::exists(rig_path);
        if (!loaded->has_rig) return;
        try {
          loaded->built = BuildModel(loaded->rest, face::LoadMuscleRig(rig_path));
        } catch (const std::exception& e) {
          loaded->built = {};
          loaded->built.error = e.what();
        }
      },
      [this, loaded, path, rig_path] {
        run_.running = false;
        live_feed_->Attach(nullptr, 0);  // before the worker goes: a tracker thread may still push
        run_.worker.reset();
        face_.mesh_path = path;
        face_.rest = std::move(loaded->rest);
        face_.report = loaded->report;
        face_.model = loaded->built.model;
        face_.expressions = loaded->built.expressions;
        face_.rig_path = rig_path;
        face_.rig_edited = false;
        ++face_.revision;
        ++face_.mesh_revision;
        if (character_.character) {  // a plain mesh replaces the character
          character_ = CharacterPart{{}, {}, {}, character_.revision + 1};
        }
        ResetPose();
        const Eigen::Vector3f s = face_.report.bounds_mm.Size();
        log_.Info("opened " + path + ": " + std::to_string(face_.rest.VertexCount()) + " vertices, " +
                  std::to_string(face_.rest.TriangleCount()) + " triangles, units " +
                  MeshUnitsName(face_.report.units_detected) + ", size " + std::to_string(static_cast<int>(s.x())) +
                  " x " + std::to_string(static_cast<int>(s.y())) + " x " + std::to_string(static_cast<int>(s.z())) +
                  " mm");
        if (!loaded->built.error.empty()) log_.Error("Build muscle rig: " + loaded->built.error);
        if (face_.model)
          log_.Info("muscle rig: " + std::to_string(face_.model->DofCount() - 1) + " muscles and a jaw on " +
                    FileName(path));
        if (mapping_.correspondences.marker_count() > 0) {
          mapping_.has_alignment = false;
          UpdateAlignment();
          PairsChanged();
        }
      });
}

JobHandle Session::EditRig(const face::MuscleRig& rig) {
  if (face_.rest.VertexCount() == 0) return jobs_.Finished("Build muscle rig", "no mesh is loaded");
  try {
    rig.Validate("edited rig");
  } catch (const std::exception& e) {
    return jobs_.Finished("Build muscle rig", e.what());
  }
  auto mesh = std::make_shared<Mesh>(face_.rest);
  auto built = std::make_shared<BuiltModel>();
  const int face_revision = face_.revision;
  return jobs_.Submit(
      "Build muscle rig", [mesh, rig, built](JobContext&) { *built = BuildModel(*mesh, rig); },
      [this, built, face_revision] {
        if (face_.revision != face_revision) throw Error("the mesh changed meanwhile; the edit was dropped");
        const bool same_dofs = face_.model && face_.model->DofCount() == built->model->DofCount();
        face_.model = built->model;
        face_.expressions = built->expressions;
        face_.rig_edited = true;
        ++face_.revision;
        if (same_dofs)
          SetPose(pose_.dofs);
        else
          ResetPose();
      });
}

JobHandle Session::TransferRig() {
  if (face_.rest.VertexCount() == 0) return jobs_.Finished("Carry the default rig", "no mesh is loaded");
  auto target = std::make_shared<Mesh>(face_.rest);
  const std::string mesh_path = face_.mesh_path;
  const int face_revision = face_.revision;
  auto built = std::make_shared<BuiltModel>();
  auto pairs = std::make_shared<perform::LandmarkPairs>();
  return jobs_.Submit(
      "Carry the default rig onto " + FileName(mesh_path),
      [=](JobContext& context) {
        const face::MuscleRig rig = face::LoadMuscleRig(perform::DefaultRigPath());
        const Mesh source = facecap::LoadMesh(perform::DefaultFaceMeshPath(), {MeshUnits::kMillimetres});
        context.progress = 0.2f;
        const face::MuscleRig carried = perform::TransferRigToMesh(rig, source, *target, pairs.get());
        context.progress = 0.7f;
        *built = BuildModel(*target, carried);
      },
      [this, built, pairs, mesh_path, face_revision] {
        if (face_.revision != face_revision) throw Error("the mesh changed meanwhile");
        face_.model = built->model;
        face_.expressions = built->expressions;
        face_.rig_path = RigPathForMesh(mesh_path);
        face_.rig_edited = true;  // not saved yet: the Face step's editor offers "Save rig"
        ++face_.revision;
        ResetPose();
        log_.Info("carried the default rig onto " + FileName(mesh_path) + " (" +
                  std::to_string(pairs->source_mm.size()) + " landmark pairs, scale " +
                  std::to_string(pairs->scale).substr(0, 5) + "); edit it in the Face step");
      });
}

Status Session::SaveRig() {
  if (!face_.model) return {false, "there is no muscle rig to save"};
  try {
    face::SaveMuscleRig(face_.model->rig(), face_.rig_path);
  } catch (const std::exception& e) {
    log_.Error(e.what());
    return {false, e.what()};
  }
  face_.rig_edited = false;
  ++face_.revision;
  log_.Info("saved the muscle rig to " + face_.rig_path);
  return {true, "saved " + face_.rig_path};
}

void Session::SetPose(const std::vector<double>& dofs, std::vector<Eigen::Vector3f> positions_mm) {
  if (!face_.model) return;
  if (static_cast<int>(dofs.size()) != face_.model->DofCount()) return;
  pose_.dofs = face_.model->ClampDofs(dofs);
  pose_.positions_mm =
      positions_mm.size() == face_.rest.positions_mm.size() ? std::move(positions_mm) : std::vector<Eigen::Vector3f>{};
  ++pose_.revision;
}

void Session::ResetPose() {
  pose_.dofs = face_.model ? face_.model->RestDofs() : std::vector<double>{};
  pose_.positions_mm.clear();
  ++pose_.reset_revision;
  ++pose_.revision;
}

bool Session::ShowExpression(const std::string& name, double intensity) {
  if (!face_.model) return false;
  for (const face::Expression& e : face_.expressions)
    if (e.name == name) {
      SetPose(face::ExpressionDofs(face_.model->rig(), e, intensity));
      return true;
    }
  return false;
}

}  // namespace facecap::session
