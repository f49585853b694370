// `facecap demo`: the whole system on the synthetic virtual subject performing a known muscle
// performance (issue 7): render calibration views and a take -> calibrate -> track -> map (auto
// correspondences + RBF) -> muscle IK -> export, then an error report per stage against the truth
// and the time per stage.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "app/command.h"
#include "facecap/calib/stereo_calibration.h"
#include "facecap/calib/target_detector.h"
#include "facecap/capture/calibration_views.h"
#include "facecap/capture/marker_layout.h"
#include "facecap/capture/playback_source.h"
#include "facecap/capture/synthetic_subject.h"
#include "facecap/core/error.h"
#include "facecap/core/file_io.h"
#include "facecap/face/expressions.h"
#include "facecap/io/marker_csv.h"
#include "facecap/perform/face_loading.h"
#include "facecap/session/export.h"
#include "facecap/session/session.h"
#include "facecap/tracking/marker_tracker.h"

namespace facecap::app {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

const char* kUsage =
    "facecap demo [--out DIR] [--frames N] [--neutral-frames N] [--calib-views N] [--solver jt|dls]\n"
    "             [--seed S] [--verbose] [--json]\n"
    "  Runs the whole system on the synthetic virtual subject (the default face with the default 12\n"
    "  markers, a known rigid head motion and a known muscle performance through the six expressions):\n"
    "  renders calibration views and a stereo take, calibrates the rig, tracks the markers, maps them\n"
    "  onto the face (auto-suggested correspondences, RBF), solves the muscle IK and exports the\n"
    "  animated face, then reports each stage's error against the truth and its time.\n"
    "  --out DIR            where to write anim.glb, curves.csv, markers.csv, setup.json, report.json\n"
    "                       (default ./facecap_demo)\n"
    "  --frames N           performance frames after the neutral ones (default 48)\n"
    "  --neutral-frames N   frames held neutral at the start for the neutral reference (default 8)\n"
    "  --calib-views N      calibration views of a 9x6 chessboard (default 8)\n"
    "  --solver jt|dls      IK solver (default dls)\n"
    "  --verbose            one line per frame on stderr (markers, IK residual, vertex error)\n"
    "  --json               print one JSON object: marker_error_mm, ik_residual_mm, vertex_rms_mm,\n"
    "                       head_rotation_error_deg, contraction_rmse, calibration, stage_ms {...}\n";

// The rendered take as a finite source (frames already in memory, with their truth beside them).
class RenderedTake : public PlaybackSource {
 public:
  explicit RenderedTake(std::shared_ptr<const std::vector<SyntheticFrame>> frames)
      : PlaybackSource({}), frames_(std::move(frames)) {}
  SourceStatus Open() override {
    MarkOpen();
    return SourceStatus::Ok();
  }
  SourceInfo Info() const override {
    SourceInfo info;
    info.kind = SourceKind::kSynthetic;
    info.description = "the demo's rendered take";
    info.frame_count = FrameCount();
    if (!frames_->empty()) {
      info.width_px = frames_->front().frame.left.cols;
      info.height_px = frames_->front().frame.left.rows;
    }
    return info;
  }

 protected:
  int64_t FrameCount() const override { return static_cast<int64_t>(frames_->size()); }
  SourceStatus LoadFrame(int64_t index, StereoFrame* frame) override {
    *frame = (*frames_)[index].frame;
    return SourceStatus::Ok();
  }
  double FrameTimeS(int64_t index) const override { return (*frames_)[index].frame.left_time_s; }

 private:
  std::shared_ptr<const std::vector<SyntheticFrame>> frames_;
};

double MsSince(Clock::time_point t0) { return std::chrono::duration<double, std::milli>(Clock::now() - t0).count(); }

double Rms(const std::vector<double>& v) {
  if (v.empty()) return 0.0;
  double s = 0;
  for (double x : v) s += x * x;
  return std::sqrt(s / v.size());
}

// The known performance: neutral for `neutral` frames, then a smooth tour of the six expressions
// (each eased in and out), at intensities below full so the IK has room in both directions.
struct Performance {
  const face::FaceModel* model = nullptr;
  std::vector<face::Expression> expressions;
  int neutral = 8, frames = 24;
  double rate_hz = 30;

  // The expression performed at `frame` and its intensity (0 while neutral).
  std::pair<int, double> At(int64_t frame) const {
    if (frame < neutral || expressions.empty()) return {-1, 0.0};
    const double u = static_cast<double>(frame - neutral) / std::max(1, frames) * expressions.size();
    const int k = std::min<int>(static_cast<int>(u), static_cast<int>(expressions.size()) - 1);
    return {k, 0.8 * std::sin(M_PI * std::clamp(u - k, 0.0, 1.0))};
  }
  std::vector<double> Dofs(int64_t frame) const {
    const auto [k, w] = At(frame);
    if (k < 0) return model->RestDofs();
    return face::ExpressionDofs(model->rig(), expressions[k], w);
  }
};

// --verbose: one frame's markers against the truth, and for each marker not tracked why not (the
// nearest candidate to the truth in each view, and where the tracker searched).
void PrintFrameDiagnosis(const TrackedFrame& tracked, const SyntheticFrame& truth, const MarkerLayout& layout,
                         const session::RecordedFrame& performed, double vertex_rms_mm) {
  double worst_mm = 0;
  int seen = 0;
  for (size_t i = 0; i < tracked.markers.size(); ++i)
    if (tracked.markers[i].point_in_left_mm) {
      worst_mm = std::max(worst_mm, (*tracked.markers[i].point_in_left_mm - truth.truth.markers[i].position_mm).norm());
      ++seen;
    }
  std::fprintf(stderr, "frame %lld: %d markers, max marker err %.2f mm, IK %.3f mm, vertex %.3f mm\n",
               static_cast<long long>(tracked.index), seen, worst_mm, performed.ik_rms_mm, vertex_rms_mm);
  for (size_t i = 0; i < tracked.markers.size(); ++i) {
    const TrackedMarker& m = tracked.markers[i];
    const MarkerTruth& t = truth.truth.markers[i];
    const double raw = m.raw_point_in_left_mm ? (*m.raw_point_in_left_mm - t.position_mm).norm() : -1;
    const double filt = m.point_in_left_mm ? (*m.point_in_left_mm - t.position_mm).norm() : -1;
    std::fprintf(stderr, "    %-14s %-7s vis %c%c (%.2f %.2f) seen %c%c raw %6.3f filt %6.3f\n",
                 layout.markers[i].name.c_str(), MarkerStatusName(m.status), t.left.visible ? 'L' : '-',
                 t.right.visible ? 'R' : '-', t.left.visible_fraction, t.right.visible_fraction,
                 m.seen_left ? 'L' : '-', m.seen_right ? 'R' : '-', raw, filt);
    if (m.status == MarkerStatus::kTracked) continue;
    for (int v = 0; v < 2; ++v) {
      const auto& cands = v == 0 ? tracked.left_candidates : tracked.right_candidates;
      const Eigen::Vector2d truth_px = v == 0 ? t.left.pixel : t.right.pixel;
      const std::optional<Eigen::Vector2d>& pred_px = v == 0 ? m.left_px : m.right_px;
      double best = 1e9;
      const MarkerCandidate* c = nullptr;
      for (const auto& k : cands)
        if ((k.centre_px - truth_px).norm() < best) best = (k.centre_px - truth_px).norm(), c = &k;
      std::fprintf(stderr,
                   "      %s: truth (%.1f %.1f), search centre %.1f px away; nearest candidate %.2f px "
                   "from truth (area %.0f, elong %.2f, fill %.2f), %zu candidates\n",
                   v == 0 ? "left" : "right", truth_px.x(), truth_px.y(), pred_px ? (*pred_px - truth_px).norm() : -1.0,
                   best, c ? c->area_px : 0.0, c ? c->elongation : 0.0, c ? c->fill : 0.0, cands.size());
    }
  }
}

int Run(const std::vector<std::string>& argv) {
  Args args(argv, {"out", "frames", "neutral-frames", "calib-views", "solver", "seed", "filter"}, {"json", "verbose"});
  const bool verbose = args.Has("verbose");
  const std::string out_dir = args.Get("out", "facecap_demo");
  const int frames = args.GetInt("frames", 48, 1, 1000000),
            neutral_frames = args.GetInt("neutral-frames", 8, 1, 100000);
  const int calib_views = args.GetInt("calib-views", 8, 1, 1000), seed = args.GetInt("seed", 1, 0);
  if (frames < 1) throw Error("--frames must be >= 1");
  if (neutral_frames < 1) throw Error("--neutral-frames must be >= 1");
  if (calib_views < 3) throw Error("--calib-views must be >= 3");
  if (seed < 0) throw Error("--seed must be >= 0");
  std::optional<perform::IkSolverKind> solver;
  if (args.Has("solver")) {
    solver = perform::ParseIkSolver(args.Get("solver"));
    if (!solver) throw Error("--solver must be jt or dls, got '" + args.Get("solver") + "'");
  }
  std::error_code ec;
  fs::create_directories(out_dir, ec);
  if (ec) throw Error(out_dir + ": cannot create the output folder (" + ec.message() + ")");
  nlohmann::json stage_ms;

  // The subject: the default face with the paper's rig (17 muscles + jaw: the 12 markers determine
  // its DOFs, so the demo can check the recovered contractions and expressions), the default
  // markers, a known performance.
  // As `facecap face` and the studio's Face step load a face: the session's LoadMeshAndRig.
  auto t0 = Clock::now();
  session::Session session;
  session.log().SetEcho(false);  // the command prints its own messages
  session.WaitOrThrow(session.LoadMeshAndRig("", perform::PaperRigPath()));
  const std::shared_ptr<const face::FaceModel> face_model = session.face().model;
  std::vector<MarkerSpec> marker_specs = LoadMarkerLayout(perform::DefaultLayoutPath());
  SnapMarkersToMesh(face_model->rest(), &marker_specs);
  Performance performance;
  performance.model = face_model.get();
  performance.expressions = session.face().expressions;  // assets/expressions/universal.json
  performance.neutral = neutral_frames;
  performance.frames = frames;
  SyntheticOptions synth;
  synth.seed = static_cast<uint64_t>(seed);
  const face::FaceModel* model_ptr = face_model.get();
  const Performance perf = performance;
  DeformationFn deformation = [model_ptr, perf](int64_t frame, double) {
    Deformation d;
    d.contractions = perf.Dofs(frame);
    model_ptr->DeformGeometric(d.contractions, &d.positions_mm);
    return d;
  };
  // The head holds still while the neutral is captured, then moves as usual.
  // (the default motion, started from where it is at t = 0 so nothing jumps).
  const Rigid3d motion_at_start_inv = DefaultHeadMotion(0, 0.0).Inverse();
  HeadMotionFn motion = [neutral_frames, motion_at_start_inv](int64_t frame, double time_s) {
    if (frame < neutral_frames) return Rigid3d{};
    return DefaultHeadMotion(frame - neutral_frames, time_s - neutral_frames / 30.0) * motion_at_start_inv;
  };
  const SyntheticSubject subject(face_model->rest(), marker_specs, synth, motion, deformation);
  stage_ms["setup"] = MsSince(t0);

  // Calibration: render the views, calibrate, compare with the true rig.
  t0 = Clock::now();
  const PlanarTarget target = ParseTargetSpec("chessboard:9x6:25");
  CalibrationViewOptions cv;
  cv.views = calib_views;
  cv.seed = static_cast<uint64_t>(seed);
  const std::vector<CalibrationView> views =
      RenderCalibrationViews(target, subject.rig(), subject.left_from_centre(), cv);
  stage_ms["render_calibration"] = MsSince(t0);
  // As the studio's Calibrate wizard solves its views: the session's Calibrate.
  t0 = Clock::now();
  std::vector<calib::StereoObservation> observations;
  for (size_t i = 0; i < views.size(); ++i)
    observations.push_back({"pair " + std::to_string(i), calib::DetectTarget(views[i].frame.left, target),
                            calib::DetectTarget(views[i].frame.right, target)});
  session.WaitOrThrow(session.Calibrate(std::move(observations), target, views.front().frame.left.size(), {}));
  const calib::StereoCalibrationResult& calibration = *session.calibration().result;
  stage_ms["calibrate"] = MsSince(t0);
  const StereoRig& rig = calibration.rig.rig;
  const StereoRig& true_rig = subject.rig();
  nlohmann::json calib_report = {
      {"stereo_rms_px", calibration.summary.rms_px},
      {"baseline_error_mm", std::abs(rig.BaselineMm() - true_rig.BaselineMm())},
      {"focal_error_px",
       std::max(std::abs(rig.left.fx_px - true_rig.left.fx_px), std::abs(rig.right.fx_px - true_rig.right.fx_px))},
      {"rotation_error_deg", RotationAngleBetween(rig.right_from_left.R, true_rig.right_from_left.R) * 180.0 / M_PI},
      {"views_used",
       std::count_if(calibration.views.begin(), calibration.views.end(), [](const auto& v) { return v.used; })}};

  // The take: render, then track with the calibrated rig.
  const int total = neutral_frames + frames;
  t0 = Clock::now();
  auto take_frames = std::make_shared<std::vector<SyntheticFrame>>();
  for (int i = 0; i < total; ++i) take_frames->push_back(subject.Render(i));
  const std::vector<SyntheticFrame>& take = *take_frames;
  stage_ms["render_take"] = MsSince(t0);
  // As `facecap track` and the studio's Track step track a take: the session's tracker (the
  // calibrated rig in use, the blue preset, the default layout) over every rendered frame.
  t0 = Clock::now();
  session.UseRig(rig, "");
  if (const session::Status st = session.UseColourPreset("blue"); !st.ok) throw Error(st.message);
  if (const session::Status st = session.UseTrackingLayout(""); !st.ok) throw Error(st.message);
  TrackerOptions topt;
  topt.neutral_frames = neutral_frames;
  topt.filter.kind = FilterKindFromName(args.Get("filter", "none"));
  session.SetTrackerOptions(topt);
  auto tracked_take = std::make_shared<session::TrackedTake>();
  tracked_take->keep_candidates = verbose;  // the per-marker diagnosis below reads them
  session.WaitOrThrow(session.TrackTake(std::make_shared<RenderedTake>(take_frames), 30.0, tracked_take));
  const MarkerLayout& layout = session.tracking().layout;
  const std::vector<TrackedFrame>& tracked = tracked_take->frames;
  MarkerCsvWriter csv(out_dir + "/markers.csv", layout.Names());
  for (const TrackedFrame& f : tracked) csv.Write(f);
  csv.Close();
  stage_ms["track"] = MsSince(t0);
  if (tracked_take->neutral_in_head_mm.empty())
    throw Error("demo: the tracker did not complete the neutral reference in " + std::to_string(neutral_frames) +
                " frames (markers not found?)");

  // Tracking errors against the truth: 3D markers (left camera frame) and the head rotation.
  // marker_err: the raw triangulated points (issue 6's accuracy); filtered_err: what the IK gets.
  std::vector<double> marker_err, filtered_err, rot_err_deg;
  int visible_both = 0, visible_tracked = 0;
  std::optional<Eigen::Matrix3d> ref_tracked, ref_true;
  for (size_t f = 0; f < take.size(); ++f) {
    const auto& truth = take[f].truth;
    for (size_t i = 0; i < layout.markers.size() && i < truth.markers.size(); ++i) {
      const auto& m = tracked[f].markers[i];
      const bool both = truth.markers[i].left.visible && truth.markers[i].right.visible;
      visible_both += both;
      visible_tracked += both && m.status == MarkerStatus::kTracked;
      if (m.status == MarkerStatus::kTracked && m.raw_point_in_left_mm && m.point_in_left_mm) {
        marker_err.push_back((*m.raw_point_in_left_mm - truth.markers[i].position_mm).norm());
        filtered_err.push_back((*m.point_in_left_mm - truth.markers[i].position_mm).norm());
      }
    }
    if (!tracked[f].camera_from_head) continue;
    if (!ref_tracked) {
      ref_tracked = tracked[f].camera_from_head->R;
      ref_true = truth.left_from_mesh.R;
    }
    // The head frame differs from the mesh frame by a constant rotation: compare motions.
    const Eigen::Matrix3d dt = tracked[f].camera_from_head->R * ref_tracked->transpose();
    const Eigen::Matrix3d dg = truth.left_from_mesh.R * ref_true->transpose();
    rot_err_deg.push_back(RotationAngleBetween(dt, dg) * 180.0 / M_PI);
  }

  // Map, as `facecap perform` and the studio's Map step map a take: the tracked take in memory
  // (what markers.csv holds), auto-suggested correspondences from the layout, the RBF.
  t0 = Clock::now();
  session.WaitOrThrow(session.UseTrackedTake(tracked_take, "the demo's tracked take"));
  session.WaitOrThrow(session.Suggest());
  const perform::RbfFitSummary rbf_summary = session.FitRbf();
  if (!session.mapping().Ready()) throw Error("demo: the map is not ready: " + rbf_summary.message);
  const perform::Correspondences& correspondences = session.mapping().correspondences;
  int correct_pairs = 0;
  for (size_t i = 0; i < marker_specs.size(); ++i)
    correct_pairs += correspondences.VertexOf(static_cast<int>(i)) == std::optional<int>(marker_specs[i].vertex);
  stage_ms["map_setup"] = MsSince(t0);

  // Perform: the session's ProcessTake (per frame map -> IK -> deform), then each recorded frame
  // against the truth.
  if (solver) session.SetIkSolver(*solver);
  session::ProcessOptions process;
  process.corrective = true;  // the face through its markers, as `facecap perform` exports it
  session.WaitOrThrow(session.ProcessTake(process));
  const session::PerformanceRecording& recording = *session.recording().recording;
  std::vector<double> ik_rms, vertex_rms, contraction_err;
  double map_ms = 0, ik_ms = 0, deform_ms = 0;
  int ik_iterations = 0, expression_frames = 0, expression_right = 0;
  std::vector<Eigen::Vector3f> performed_mesh, true_mesh;
  for (int k = 0; k < recording.frame_count(); ++k) {
    const session::RecordedFrame& out = recording.frames[k];
    const SyntheticFrame& truth_frame = take.at(static_cast<size_t>(out.index));
    map_ms += out.timings.map_ms;
    ik_ms += out.timings.ik_ms;
    deform_ms += out.timings.deform_ms;
    ik_iterations += out.ik_iterations;
    const auto [true_k, true_w] = performance.At(out.index);
    if (true_k >= 0 && true_w >= 0.4) {  // clearly performed: is it recognised?
      ++expression_frames;
      expression_right += out.expression.name == performance.expressions[true_k].name;
    }
    if (out.markers_used > 0) ik_rms.push_back(out.ik_rms_mm);
    const std::vector<double>& truth_dofs = truth_frame.truth.contractions;
    session::OutputMesh(recording, *face_model, k, &performed_mesh);
    face_model->DeformGeometric(truth_dofs, &true_mesh);
    double sum = 0;
    for (size_t i = 0; i < true_mesh.size(); ++i) sum += (performed_mesh[i] - true_mesh[i]).squaredNorm();
    vertex_rms.push_back(std::sqrt(sum / true_mesh.size()));
    if (verbose)
      PrintFrameDiagnosis(tracked.at(static_cast<size_t>(out.index)), truth_frame, layout, out, vertex_rms.back());
    for (int d = 0; d < face_model->DofCount(); ++d) contraction_err.push_back(out.dofs[d] - truth_dofs[d]);
  }
  stage_ms["map"] = map_ms;
  stage_ms["ik"] = ik_ms;
  stage_ms["deform"] = deform_ms;

  // Export, as `facecap perform` does: the compact animated face, the curves; and the setup.
  t0 = Clock::now();
  session::ExportOptions exported;
  exported.path = out_dir + "/anim.glb";
  exported.glb_name = "facecap_demo_face";
  session.WaitOrThrow(session.Export(session::ExportKind::kGlb, exported));
  const session::ExportReport& glb = session.exports().last[static_cast<int>(session::ExportKind::kGlb)].report;
  exported.path = out_dir + "/curves.csv";
  session.WaitOrThrow(session.Export(session::ExportKind::kCurves, exported));
  if (const session::Status st = session.SaveSetup(out_dir + "/setup.json"); !st.ok) throw Error(st.message);
  stage_ms["export"] = MsSince(t0);

  double total_ms = 0;
  for (const auto& [k, v] : stage_ms.items()) total_ms += v.get<double>();
  stage_ms["total"] = total_ms;
  const double max_vertex = vertex_rms.empty() ? 0 : *std::max_element(vertex_rms.begin(), vertex_rms.end());
  nlohmann::json report = {
      {"frames", total},
      {"calibration", calib_report},
      {"marker_error_mm", Rms(marker_err)},
      {"marker_error_max_mm", marker_err.empty() ? 0.0 : *std::max_element(marker_err.begin(), marker_err.end())},
      {"marker_error_filtered_mm", Rms(filtered_err)},
      {"filter", FilterKindName(topt.filter.kind)},
      {"markers_visible_both", visible_both},
      {"markers_visible_tracked", visible_tracked},
      {"head_rotation_error_deg", Rms(rot_err_deg)},
      {"correspondences_correct", correct_pairs},
      {"rbf_residual_mm", rbf_summary.final_cost},
      {"ik_solver", perform::IkSolverName(session.ik().solver)},
      {"ik_residual_mm", Rms(ik_rms)},
      {"ik_iterations_per_frame",
       recording.frames.empty() ? 0.0 : static_cast<double>(ik_iterations) / recording.frame_count()},
      {"vertex_rms_mm", Rms(vertex_rms)},
      {"vertex_rms_max_mm", max_vertex},
      {"contraction_rmse", Rms(contraction_err)},
      {"expression_accuracy", expression_frames ? static_cast<double>(expression_right) / expression_frames : 0.0},
      {"glb_bytes", glb.glb.bytes},
      {"out", out_dir},
      {"stage_ms", stage_ms}};
  WriteFileAtomically(out_dir + "/report.json", report.dump(2) + "\n");
  if (args.Has("json")) {
    std::printf("%s\n", report.dump(2).c_str());
    return 0;
  }
  std::printf("facecap demo: %d frames of the virtual subject (%d neutral), outputs in %s\n", total, neutral_frames,
              out_dir.c_str());
  std::printf("  calibrate  %d views, stereo RMS %.3f px, baseline error %.3f mm, focal error %.2f px  (%.0f ms)\n",
              calib_report["views_used"].get<int>(), calibration.summary.rms_px,
              calib_report["baseline_error_mm"].get<double>(), calib_report["focal_error_px"].get<double>(),
              stage_ms["calibrate"].get<double>());
  std::printf(
      "  track      3D marker error %.3f mm RMS raw (max %.3f), %.3f mm filtered (%s); %d/%d visible "
      "markers tracked; head rotation error %.3f deg  (%.0f ms)\n",
      Rms(marker_err), report["marker_error_max_mm"].get<double>(), Rms(filtered_err), FilterKindName(topt.filter.kind),
      visible_tracked, visible_both, Rms(rot_err_deg), stage_ms["track"].get<double>());
  std::printf("  map        %d/%zu correspondences as placed, RBF residual %.2g mm  (%.1f ms)\n", correct_pairs,
              marker_specs.size(), rbf_summary.final_cost, stage_ms["map_setup"].get<double>());
  std::printf("  IK (%s)   marker residual %.3f mm RMS, %.1f iterations/frame  (%.1f ms)\n",
              perform::IkSolverName(session.ik().solver), Rms(ik_rms), report["ik_iterations_per_frame"].get<double>(),
              ik_ms);
  std::printf("  face       vertex RMS vs truth %.3f mm (worst frame %.3f), contraction RMSE %.3f  (deform %.1f ms)\n",
              Rms(vertex_rms), max_vertex, Rms(contraction_err), deform_ms);
  std::printf("  expression %d of %d frames (intensity >= 0.4) estimated as the expression performed\n",
              expression_right, expression_frames);
  std::printf("  export     anim.glb (%.1f MB), curves.csv, markers.csv, setup.json, report.json  (%.0f ms)\n",
              glb.glb.bytes / 1e6, stage_ms["export"].get<double>());
  std::printf("  total      %.1f s\n", total_ms / 1000.0);
  return 0;
}

FACECAP_COMMAND({"demo", "the whole system on the synthetic subject, with errors vs truth", kUsage, Run});

}  // namespace
}  // namespace facecap::app
