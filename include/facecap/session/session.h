// The project as one object: everything a capture session makes (the source, the stereo rig, the
// tracked markers, the mesh and its muscle rig, the face's pose, the marker take, the mapping, the
// IK settings, the recorded performance) and the named operations that change it. Display-free:
// the studio's steps are views that read it and issue operations; tests drive it directly.
//
// Each part carries a revision that grows whenever the part changes, so a view can cache what it
// derives (a GPU upload, a plot) and a running pipeline knows when to rebuild. Heavy operations
// run on the job system and return its handle (ok / failed(message) / progress / cancel); quick
// ones return a typed result. An operation refused for bad input gives a failed handle (or result)
// with a message saying what is missing, and the error in the log; nothing already made is lost.
#pragma once

#include <Eigen/Core>
#include <functional>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "facecap/calib/stereo_calibration.h"
#include "facecap/calib/view_collector.h"
#include "facecap/capture/capture_session.h"
#include "facecap/core/camera.h"
#include "facecap/core/mesh.h"
#include "facecap/core/mesh_io.h"
#include "facecap/core/planar_target.h"
#include "facecap/face/expressions.h"
#include "facecap/face/face_model.h"
#include "facecap/face/muscle_rig.h"
#include "facecap/perform/correspondences.h"
#include "facecap/perform/frame_latency.h"
#include "facecap/perform/rbf.h"
#include "facecap/perform/rom_take.h"
#include "facecap/perform/setup_file.h"
#include "facecap/session/character.h"
#include "facecap/session/export.h"
#include "facecap/session/jobs.h"
#include "facecap/session/live_feed.h"
#include "facecap/session/log.h"
#include "facecap/session/marker_take.h"
#include "facecap/session/perform_run.h"
#include "facecap/session/performance_recording.h"
#include "facecap/session/source_request.h"
#include "facecap/session/streaming.h"
#include "facecap/session/tracked_markers.h"
#include "facecap/session/tracking.h"
#include "facecap/tracking/colour_predicate.h"
#include "facecap/tracking/marker_layout.h"

namespace facecap::session {

// The open camera source (Capture opens it; Calibrate and Track read its frames).
struct SourcePart {
  std::unique_ptr<CaptureSession> capture;  // started; null when none is open
  PlaybackSource* playback = nullptr;       // inside `capture` when the source is finite
  std::string label;                        // what is open, for the panel
  std::optional<StereoRig> truth_rig;       // synthetic sources: the rig that rendered them
  // Recording a take from it (StartRecording / StopRecording, or SourceRequest::record_from_start).
  std::string recording_dir;  // the take being written; empty: not recording
  std::string last_take_dir;  // the last take finished; empty: none yet
  TakeWriterStats last_take;  // its writer's final counts
  int revision = 0;
};

// The last stereo calibration solved (Calibrate's wizard shows it; saving it makes it the rig in use).
// The wizard's kept views are Session::calibration_views() (calib/view_collector.h).
struct CalibrationPart {
  std::optional<calib::StereoCalibrationResult> result;
  // The verdict on the last view offered (OfferCalibrationView).
  struct Offer {
    int number = 0;    // 1 for the first view offered
    std::string name;  // "view 3 (frame 120)"
    calib::ViewVerdict verdict;
    bool automatic = false;
  };
  std::optional<Offer> last_offer;
  int offers = 0;          // views offered so far (each offer's number)
  int views_revision = 0;  // grows with every view judged, removed or dropped (not with a solve)
  int revision = 0;        // grows with every solve
};

// The colour predicate the tracker segments the markers with (paper sec. 4, Kjeldsen & Kender):
// a preset sticker colour, or one trained from brushed samples (kept when a preset is chosen).
struct ColourPart {
  std::optional<ColourPredicate> predicate;                // in use; none yet: the "blue" preset
  std::optional<ColourPredicate> trained;                  // the last one trained
  std::optional<ColourSeparability> trained_separability;  // on the samples it was trained from
  int revision = 0;
};

// The calibrated stereo rig in use (Calibrate solves or loads it; Track triangulates with it).
struct RigPart {
  std::optional<StereoRig> rig;
  std::string path;  // where it was saved or loaded; empty: this session's solve, unsaved
  int revision = 0;
};

// The mesh and the muscle rig built on it (the face model), with the expressions it can show.
struct FacePart {
  std::string mesh_path;
  Mesh rest;  // as loaded, millimetres
  MeshLoadReport report;
  std::shared_ptr<const face::FaceModel> model;  // null: no rig for this mesh (yet)
  int mesh_revision = 0;                         // grows with a new mesh only (not with a new rig on it)
  std::string rig_path;                          // where the rig came from / is saved to
  bool rig_edited = false;                       // edited or carried, not saved yet
  std::vector<face::Expression> expressions;
  // The last actor calibration (FitActorRig): the model it made and its record for the setup file
  // (perform::RomFit::ToJson); SaveSetup writes the record while that model is the face's.
  std::shared_ptr<const face::FaceModel> actor_fit_model;
  nlohmann::json actor_fit;
  std::shared_ptr<const perform::RomFit> actor_fit_result;  // this session's last fit (null: none, or loaded)
  JobHandle actor_fit_job;  // the last FitActorRig, whoever asked: running, ok, failed (its message), cancelled
  int revision = 0;
};

// What the face shows now: its DOFs (muscles then the jaw, rad), and the deformed vertices when
// whoever set the pose already computed them (the performance worker); else views deform it.
struct PosePart {
  std::vector<double> dofs;
  std::vector<Eigen::Vector3f> positions_mm;  // empty, or one per rest vertex
  int reset_revision = 0;                     // grows with ResetPose: a simulated skin snaps to rest
  int revision = 0;
};

// Where the markers being mapped and performed come from.
enum class MarkerSource { kTake, kLive };
// A proposed correspondence's review state, per marker.
enum class PairState { kNone, kSuggested, kAccepted, kManual };

// The markers to map (from the take or the live tracker's neutral) and their map onto the mesh
// (paper sec. 6.1): marker -> vertex pairs, their review state, and the RBF fitted on them.
struct MappingPart {
  MarkerSource source = MarkerSource::kTake;
  std::shared_ptr<const MarkerTake> take;  // a loaded marker file or the synthetic take
  std::vector<std::string> names;          // layout order
  std::vector<bool> anchors;
  std::vector<Eigen::Vector3d> neutral_in_head_mm;  // NaN = never seen
  perform::Correspondences correspondences;
  std::vector<PairState> pair_state;
  std::vector<double> suggested_distance_mm;  // from the last Suggest (NaN if none)
  // mesh_from_head similarity used to draw the neutral markers on the mesh (x_mesh = s R x + t).
  bool has_alignment = false;
  double align_scale = 1.0;
  Eigen::Matrix3d align_R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d align_t_mm = Eigen::Vector3d::Zero();
  perform::RbfOptions rbf_options;
  std::optional<perform::Rbf3d> rbf;
  perform::RbfFitSummary rbf_summary;
  // The marker layout the markers come from (the tracker's): Suggest proposes from it, SaveSetup
  // keeps it. Null: the default 12 markers.
  std::shared_ptr<const MarkerLayout> layout;
  // The setup file last loaded: SaveSetup keeps what it holds beyond the session's parts (the
  // cameras, the colour predicate, the tracker's options and template). Null: none.
  std::shared_ptr<const perform::SetupFile> loaded_setup;
  int revision = 0;
  // The take's frames the neutral was averaged over (UseNeutralFrames; "" = the tracker's neutral).
  std::string neutral_frames;
  // Ready to perform: at least 4 pairs and a fitted RBF.
  bool Ready() const { return rbf.has_value() && correspondences.AssignedCount() >= 4; }
  int CountIn(PairState state) const;
  Eigen::Vector3f Aligned(const Eigen::Vector3d& marker_in_head_mm) const;  // onto the mesh, mm
};

// How the markers drive the face (archived in the setup file).
struct IkPart {
  perform::IkSolverKind solver = perform::IkSolverKind::kDampedLeastSquares;
  perform::DeformMode mode = perform::DeformMode::kGeometric;  // physical: the layered tissue
  perform::IkOptions options;                                  // the solver's settings (its `solver` is the one above)
  perform::CorrectiveOptions corrective;                       // what follows the IK (default: the surface layer)
  int revision = 0;
};

// How ProcessTake runs the take.
struct ProcessOptions {
  bool realtime = false;  // replay the take at its own rate (for a stream); else as fast as it goes
  // Physical mode (IkPart::mode): the layered tissue is simulated in the job and each frame's skin
  // is kept for the export (12 bytes per vertex per frame, in a temporary file: memory stays
  // bounded on long takes); else the recording keeps contractions only and a view simulates the
  // skin when it shows them.
  bool simulate_tissue = false;
  // What the muscles miss at the markers is spread over the surface (IkPart::corrective) in the
  // recorded frames, so the exported face passes through its markers (`facecap perform`'s default);
  // false: the muscles alone, as the Perform view shows a processed frame from its DOFs.
  bool corrective = false;
};

// How LoadSetup takes a setup's markers.
struct SetupLoadOptions {
  // false (the Map step): the setup's markers, pairs and neutral are taken as they are. true
  // (`facecap perform --setup`): the markers already loaded (a take) stay; the setup's pairs go
  // onto them by name, its neutral replaces theirs where it has one, and a setup without pairs is
  // fine (Suggest next, from the setup's layout).
  bool onto_loaded_markers = false;
  // true (`facecap fit-rig --setup`): an inline rig that an earlier actor fit made is not taken;
  // the face gets its mesh's own rig (rig file or default), which a new fit starts from.
  bool refit_actor = false;
};

// The recorded performance (what Export writes) and the frame on the face.
struct RecordingPart {
  std::shared_ptr<const PerformanceRecording> recording;
  int shown_frame = -1;  // the recorded frame on the face; -1: none
  int revision = 0;
};

// The last export of each kind and how it ended (the Export step shows it beside each button).
struct ExportsPart {
  struct Outcome {
    JobHandle job;        // running, ok or failed
    std::string path;     // the file it writes
    std::string summary;  // what it wrote ("128 rows x 18 DOFs"), once ok
    ExportReport report;  // the same with the .glb's numbers, once ok
  };
  Outcome last[kExportKindCount];  // ExportKind order
  int revision = 0;
};

// A quick operation's outcome.
struct Status {
  bool ok = true;
  std::string message;  // what was done, or why not
};

class Session {
 public:
  Session();
  ~Session();
  Session(const Session&) = delete;
  Session& operator=(const Session&) = delete;

  Log& log() { return log_; }
  JobQueue& jobs() { return jobs_; }
  // Once per UI frame (or in a test's loop): finishes completed jobs and moves the performance
  // run along (feeds the worker at the take's rate, collects results, shows the newest).
  void Poll();
  // Polls until `handle` finished; then true when it succeeded.
  bool Wait(const JobHandle& handle);
  // For the command-line tools, which run each operation to its end: Wait, then rethrow the
  // failure as the work threw it (JobHandle::RethrowIfFailed), so a command's messages and exit
  // codes are those of the same work run inline.
  void WaitOrThrow(const JobHandle& handle);

  const SourcePart& source() const { return source_; }
  CaptureSession* capture() { return source_.capture.get(); }  // playback and recording controls
  const CaptureSession* capture() const { return source_.capture.get(); }
  const CalibrationPart& calibration() const { return calibration_; }
  // The calibration wizard's kept views and their coverage; null before the first view offered.
  const calib::ViewCollector* calibration_views() const { return view_collector_.get(); }
  const RigPart& rig() const { return rig_; }
  const ColourPart& colour() const { return colour_; }
  // The predicate in use (the "blue" preset until another is chosen); throws facecap::Error when
  // the preset file cannot be read.
  ColourPredicate ColourInUse() const;
  const TrackedMarkers& markers() const { return markers_; }
  const TrackingPart& tracking() const { return tracking_; }
  const FacePart& face() const { return face_; }
  const PosePart& pose() const { return pose_; }
  const MappingPart& mapping() const { return mapping_; }
  const IkPart& ik() const { return ik_; }
  const RecordingPart& recording() const { return recording_; }
  const PerformRun& run() const { return run_; }
  const ExportsPart& exports() const { return exports_; }
  const StreamingPart& streaming() const { return streaming_; }
  const CharacterPart& character() const { return character_; }
  // The live path off the UI thread (live_feed.h): the open source's frames on the capture thread,
  // and the tracker's results straight into a live run's worker. Thread-safe; kept across sources.
  FrameTap& frame_tap() { return *frame_tap_; }
  std::shared_ptr<LiveFeed> live_feed() { return live_feed_; }

  // --- Source and rig ---
  // Builds the source on a worker, then starts it (a take being recorded from the old one is
  // finished first). With request.record_from_start the take holds every frame from the first.
  JobHandle OpenSource(const SourceRequest& request);
  void CloseSource();  // finishes a take being recorded first
  // Records every following frame of the running source into a new take folder (its metadata
  // carries the rig in use, else a synthetic source's true rig). Fails with the reason when no
  // source runs, a take is being recorded already, or the folder cannot be used.
  Status StartRecording(const TakeWriterOptions& options);
  // Finishes the take being recorded (drains the writer's queue) into source().last_take; returns
  // its final counts (all zero when nothing was recording).
  TakeWriterStats StopRecording();
  // Solves the stereo rig from the wizard's views (Zhang or Tsai 1987, then joint refinement;
  // calib/stereo_calibration.h) with progress and cancel; the result goes to calibration().
  JobHandle Calibrate(std::vector<calib::StereoObservation> views, const PlanarTarget& target, cv::Size image_size,
                      const calib::StereoCalibrationOptions& options);
  void UseRig(const StereoRig& rig, const std::string& path);
  // The target the wizard's views are of; another target drops the views taken (logged).
  void UseCalibrationTarget(const PlanarTarget& target);
  // Detects the target in both images of `frame` at full precision (on a worker), then keeps the
  // view when the collector accepts it (fully seen, sharp, a new pose); the verdict goes to
  // calibration().last_offer. Refused with no target or no frame.
  JobHandle OfferCalibrationView(const StereoFrame& frame, bool automatic);
  void RemoveCalibrationView(int index);
  // Calibrate on the kept views (refused when there are none).
  JobHandle CalibrateViews(const calib::StereoCalibrationOptions& options);
  // A preset sticker colour ("blue", "green", "red", "yellow") or a predicate file.
  Status UseColourPreset(const std::string& name_or_path);
  Status UseTrainedColour();  // the last trained predicate again
  // Trains a predicate from marker (positive) and background (negative) samples, BGR, and uses it.
  JobHandle TrainColour(std::vector<cv::Vec3b> positive_bgr, std::vector<cv::Vec3b> negative_bgr);
  // The Track step's latest frame; a first neutral makes it the markers to map when no take is loaded.
  // (The live tracker publishes its own results in Poll; this stays for other trackers and tests.)
  void PublishTrackedMarkers(TrackedMarkers markers);
  void ClearTrackedMarkers();

  // --- Tracking (tracking(); paper sec. 4) ---
  // The live tracker runs on a worker thread over the open source's frames: TrackFrame hands it
  // the newest (dropped when it is busy or frozen; the first frame builds it), Poll publishes its
  // results as markers(). Changing the source, the layout or the options drops the worker.
  // By default the worker takes the source's frames on the capture thread (frame_tap(), the live
  // path of issue 13) and TrackFrame's frame only builds it; SetTrackingFromCapture(false) makes
  // TrackFrame its only feed (frames that are not the source's: tests, a filtering UI).
  void TrackFrame(const StereoFrame& frame, int64_t sequence, const perform::CaptureClock& clock);
  void SetTrackingFromCapture(bool from_capture);
  void SetTrackingEnabled(bool enabled);
  // A marker layout file ("" = the default layout); a bad file fails with its message, the layout
  // in use stays.
  Status UseTrackingLayout(const std::string& path);
  void SetTrackerOptions(const TrackerOptions& options);  // throws facecap::Error for bad options
  void SetTrackingFilter(const FilterSettings& filter);   // the running tracker takes it between frames
  void SetNeutralFrames(int frames);                      // for the next neutral (>= 1)
  void CaptureNeutral(int frames);                        // records the neutral over the next frames
  void ResetTrackingTemplate();                           // initialise again from the layout
  // Initialises the template from clicked marker pixels in layout order (right empty: epipolar
  // matching); a click that finds no candidate within 10 px is logged as the error.
  void LabelFromClicks(std::vector<Eigen::Vector2d> left_px, std::vector<Eigen::Vector2d> right_px);
  void FreezeTracking(bool frozen);           // frozen: frames are dropped, the last result stays
  void RequestTrackingMasks(bool requested);  // the predicate's masks in each snapshot
  void RetryTracking();                       // after a failure to build the tracker
  // Tracks every frame of a recorded take (opened and started by the job; none dropped) with a
  // tracker built like the live one from the rig in use, the colour predicate in use and the
  // tracking layout and options; a centred filter smooths the whole take afterwards (zero phase).
  // `fallback_rate_hz` is the rate of a source that reports none. The frames go to `out` (also
  // the warnings when the take fails part way). Refused with no rig in use.
  JobHandle TrackTake(std::shared_ptr<StereoSource> source, double fallback_rate_hz, std::shared_ptr<TrackedTake> out);

  // --- Mesh and face model ---
  // Loads a mesh and, when its rig file exists (RigPathForMesh), builds the face model on it.
  JobHandle LoadMesh(const std::string& path, const MeshLoadOptions& options = {});
  // As the command-line tools load a face (perform::LoadFaceModel): "" is the default face; the rig
  // from `rig_path`, or when it is "" the default rig (the default face) or the default rig carried
  // onto the mesh (rig_transfer.h; marked edited, unsaved). An unreadable mesh or rig fails the
  // handle with the file's name (RethrowIfFailed gives the loader's own exception).
  // `inline_rig` (a setup's muscle_rig JSON; null: none) replaces the rig file when rig_path is "".
  JobHandle LoadMeshAndRig(const std::string& mesh_path, const std::string& rig_path,
                           const nlohmann::json& inline_rig = {});
  // Rebuilds the face model from an edited rig (Validate()d first: a bad rig fails the handle).
  JobHandle EditRig(const face::MuscleRig& rig);
  // Carries the default rig onto a mesh that has none (landmark pairs + RBF warp; rig_transfer.h).
  JobHandle TransferRig();
  Status SaveRig();
  void SetPose(const std::vector<double>& dofs, std::vector<Eigen::Vector3f> positions_mm = {});
  void ResetPose();
  // Poses the face as a named expression at an intensity (0..1); false when there is no such one.
  bool ShowExpression(const std::string& name, double intensity);

  // A character with its own named blendshapes (issue 13; character.h): a .glb with morph targets,
  // or a neutral OBJ + one OBJ per shape. Its neutral becomes the face (the default rig carried onto
  // it, as TransferRig does); from then on the run solves its weights every frame, the viewport
  // shows them, the stream carries them by name and the .glb export writes its own targets.
  // `rig_path` / `inline_rig` choose another rig for its neutral, as LoadMeshAndRig does.
  JobHandle LoadCharacter(const std::string& path, const std::vector<std::string>& shape_objs = {},
                          const std::string& rig_path = "", const nlohmann::json& inline_rig = {});

  // --- Markers and mapping ---
  // Loads a marker take ("synth" = the virtual subject performing on the current face's rig).
  // `use_carried`: the markers the tracker carried (stale positions) drive the IK too.
  JobHandle LoadTake(const std::string& path_or_synth, bool use_carried = false);
  // The same from a take TrackTake kept in memory (labelled by its layout's names), as its marker
  // CSV would load without the file: `facecap demo` maps and performs what it tracked.
  // Fails with the reason for no frames or a frame whose marker count is not the layout's.
  JobHandle UseTrackedTake(std::shared_ptr<const TrackedTake> take, const std::string& source,
                           bool use_carried = false);
  void UseMarkerSource(MarkerSource source);
  // The marker layout the markers come from (a layout file; "" = the default 12); a bad file
  // fails with its message and the layout in use stays. Drops no pairs.
  Status UseMappingLayout(const std::string& path);
  // Proposes a vertex per marker from the mapping's layout (perform::SuggestFromLayout).
  JobHandle Suggest();
  // Pairs from a correspondences file (`where` names it in messages), by marker name onto the
  // markers being mapped, accepted. Fails when none of its markers is among them; the pairs stay.
  Status UseCorrespondences(const perform::Correspondences& given, const std::string& where);
  void AcceptPair(int marker);
  void AcceptAllPairs();
  // Gives `marker` that vertex (a click); a marker that had it loses it, and is returned.
  std::optional<int> AssignVertex(int marker, int vertex);
  void ClearPair(int marker);
  void ClearAllPairs();
  // The neutral of the markers being mapped: their mean over `range` of the loaded take's frames
  // (a range-of-motion take's neutral, `fit-rig --neutral-frames`). The RBF, fitted on the old
  // neutral, is dropped (FitRbf again). Fails with the reason when no take is loaded or the take
  // has no frame in the range; the neutral stays.
  Status UseNeutralFrames(const perform::FrameRange& range);
  void SetRbfOptions(const perform::RbfOptions& options);
  // Fits the RBF from the neutral markers onto their vertices (a small dense solve, done at once).
  perform::RbfFitSummary FitRbf();
  Status SaveSetup(const std::string& path);
  // Loads a setup file; when it names another mesh, that mesh is loaded (the handle covers it).
  // Its IK options, corrective layer and marker layout come with it; an inline rig (a fitted
  // actor's) is the face's when the mesh is loaded.
  JobHandle LoadSetup(const std::string& path, const SetupLoadOptions& options = {});
  // Calibrates the rig to the actor (issue 12): the loaded marker take as a range-of-motion take
  // (perform/rom_take.h: its neutral and held expressions, given as frame ranges or found), carried
  // into mesh space by the mapping's pairs and RBF, fits each muscle's attachment, zone and fall-off
  // (perform::FitRigToActor). The fitted rig becomes the face's (unsaved, like an edit) and
  // SaveSetup stores it inline with the fit's record (face().actor_fit; the typed result with the
  // IK residual before and after over the holds is face().actor_fit_result). The solve reports no
  // fraction done (its stage names the muscles); Cancel drops its result. Fails with the reason
  // when there is no take, no face model or no fitted mapping, or the take has no hold.
  JobHandle FitActorRig(const perform::RomDescription& rom, const perform::ActorFitOptions& options = {});

  // --- Performing ---
  void SetIkSolver(perform::IkSolverKind solver);
  void SetDeformMode(perform::DeformMode mode);
  // Every IK setting (perform::IkOptions::IsValid is checked by the pipeline; its solver too).
  void SetIkOptions(const perform::IkOptions& options);
  void SetCorrective(const perform::CorrectiveOptions& options);
  // The whole take through a fresh pipeline into a new recording: per frame the contractions, the
  // IK's residuals and timings, the corrective layer's residuals, the 52 ARKit channels, the head's
  // motion (from the take's camera-frame positions, when it has them) and a character's weights.
  // While a stream is on (StartStream), every frame is sent the moment it is solved.
  JobHandle ProcessTake(const ProcessOptions& options = {});
  // Streams the markers (the take at its rate, or the live tracker) through the worker; records
  // each performed frame when `record`. Fails with the reason when the mapping is not ready.
  Status StartRun(const RunOptions& options);
  void StopRun();  // the worker's last frames still arrive; the report follows them
  void SetRunOptions(const RunOptions& options) { run_.options = options; }  // loop and speed while running
  void ShowRecordedFrame(int frame);

  // --- Streaming (issue 13) ---
  // Opens an OSC/UDP stream to host:port; from then on every frame the run performs (a take
  // replayed at its rate, or the live tracker) is sent as one bundle: the ARKit channels, the
  // muscles and jaw, the head pose, the markers. A host that does not resolve or a bad port fails
  // with the message (also in streaming().error) and leaves a stream already open as it was.
  Status StartStream(const StreamRequest& request);
  void StopStream();

  // --- Export ---
  JobHandle Export(ExportKind kind, const ExportOptions& options);

 private:
  void AdoptTake(std::shared_ptr<const MarkerTake> take);
  void AdoptMarkers(const std::vector<std::string>& names, const std::vector<bool>& anchors,
                    const std::vector<Eigen::Vector3d>& neutral);
  void PairsChanged();
  JobHandle LoadFace(const std::string& mesh_path, const std::string& rig_path, const nlohmann::json& inline_rig,
                     std::function<void()> then);
  JobHandle LoadCharacterThen(const std::string& path, const std::vector<std::string>& shape_objs,
                              const std::string& rig_path, const nlohmann::json& inline_rig,
                              std::function<void()> then);
  void UpdateAlignment();
  JobHandle StartActorFit(const perform::RomDescription& rom, const perform::ActorFitOptions& options);
  std::shared_ptr<PerformanceRecording> NewRecording() const;
  perform::PipelineOptions PipelineOptions() const;
  void PollRun();
  void PollStream();
  const MarkerLayout& TrackingLayout();  // loads the layout at its first use; throws facecap::Error
  TrackerInputs TrackerInputsFor(StereoRig rig);
  StereoRig ChooseTrackingRig(std::string* description, bool* fallback) const;
  void MakeTrackingWorker(const StereoFrame& frame);
  void DropTrackingWorker();
  void PollTracking();

  Log log_;
  JobQueue jobs_{&log_};
  SourcePart source_;
  CalibrationPart calibration_;
  std::optional<PlanarTarget> calibration_target_;
  std::unique_ptr<calib::ViewCollector> view_collector_;
  RigPart rig_;
  ColourPart colour_;
  TrackedMarkers markers_;
  TrackingPart tracking_;
  FacePart face_;
  PosePart pose_;
  MappingPart mapping_;
  IkPart ik_;
  RecordingPart recording_;
  PerformRun run_;
  ExportsPart exports_;
  StreamingPart streaming_;
  CharacterPart character_;
  std::shared_ptr<FrameTap> frame_tap_ = std::make_shared<FrameTap>();
  std::shared_ptr<LiveFeed> live_feed_ = std::make_shared<LiveFeed>();
};

// The rig file used for a mesh: assets/rigs/default_rig.json for the default face, else
// "<mesh stem>_rig.json" beside the mesh.
std::string RigPathForMesh(const std::string& mesh_path);
// True for the default face (the one the marker layout was made on).
bool IsDefaultFace(const std::string& mesh_path);
std::string DefaultFacePath();

}  // namespace facecap::session
