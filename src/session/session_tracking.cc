// The Session's tracking operations (paper sec. 4, Algorithm 1): the live tracker on the open
// source's frames (a worker thread, track_worker.h) and a recorded take tracked frame by frame.
// Both build their tracker the same way (TrackerInputsFor, then Build), from the same parts.
#include <algorithm>
#include <cmath>

#include "facecap/calib/synthetic_views.h"
#include "facecap/capture/synthetic_subject.h"
#include "facecap/core/error.h"
#include "facecap/session/session.h"
#include "facecap/tracking/take_smoother.h"

namespace facecap::session {
namespace {

// The frame a damaged image leaves in a tracked take: every marker lost, the time one period on.
TrackedFrame UnreadableFrame(int64_t position, const std::vector<TrackedFrame>& before, int marker_count,
                             double rate_hz) {
  TrackedFrame f;
  const double period_s = rate_hz > 0 ? 1.0 / rate_hz : 0.0;
  f.index = before.empty() ? position : before.back().index + 1;
  f.time_s = before.empty() ? static_cast<double>(position) * period_s : before.back().time_s + period_s;
  f.template_initialised = !before.empty() && before.back().template_initialised;
  f.markers.resize(marker_count);  // default TrackedMarker: lost, nothing seen
  return f;
}

}  // namespace

const MarkerLayout& Session::TrackingLayout() {
  if (tracking_.layout.markers.empty())
    tracking_.layout =
        tracking_.layout_path.empty() ? LoadDefaultTrackingLayout() : LoadTrackingLayout(tracking_.layout_path);
  return tracking_.layout;
}

std::unique_ptr<MarkerTracker> TrackerInputs::Build() const {
  return std::make_unique<MarkerTracker>(rig, layout, predicate, options);
}

TrackerInputs Session::TrackerInputsFor(StereoRig rig) {
  return {std::move(rig), TrackingLayout(), ColourInUse(), tracking_.options};
}

// The rig the live tracker uses: the calibrated rig in use, else the rig that rendered a synthetic
// source, else the synthetic subject's default truth rig for a synthetic source, else calib's
// reference rig (flagged as a fallback).
StereoRig Session::ChooseTrackingRig(std::string* description, bool* fallback) const {
  *fallback = false;
  if (rig_.rig) {
    *description = "the calibrated rig " + (rig_.path.empty() ? std::string("(this session)") : rig_.path);
    return *rig_.rig;
  }
  if (source_.truth_rig) {
    *description = "the synthetic source's truth rig";
    return *source_.truth_rig;
  }
  if (source_.capture && source_.capture->Stats().info.kind == SourceKind::kSynthetic) {
    *description = "the synthetic subject's truth rig (default options)";
    return MakeVirtualRig().rig;
  }
  *fallback = true;
  *description = "calib's reference rig: not this camera pair's calibration (3D is approximate)";
  return calib::ReferenceStereoRig();
}

void Session::DropTrackingWorker() {
  TrackingPart& t = tracking_;
  if (!t.worker && !t.snapshot) return;
  if (t.tap_token) frame_tap_->Unsubscribe(t.tap_token);
  t.tap_token = 0;
  t.worker.reset();
  t.snapshot.reset();
  t.worker_source = nullptr;
  t.last_submitted_index = -1;
  ++t.worker_revision;
  ++t.revision;
  ClearTrackedMarkers();
}

void Session::MakeTrackingWorker(const StereoFrame& frame) {
  TrackingPart& t = tracking_;
  try {
    const MarkerLayout& layout = TrackingLayout();
    StereoRig rig = ChooseTrackingRig(&t.rig_description, &t.rig_is_fallback);
    if (frame.left.cols != rig.left.width_px || frame.left.rows != rig.left.height_px)
      throw Error("the rig (" + t.rig_description + ") is for " + std::to_string(rig.left.width_px) + "x" +
                  std::to_string(rig.left.height_px) + " images but the source delivers " +
                  std::to_string(frame.left.cols) + "x" + std::to_string(frame.left.rows) +
                  ": calibrate this camera pair in the Calibrate step");
    t.rig = rig;
    t.colour_revision = colour_.revision;
    t.worker = std::make_shared<TrackWorker>(TrackerInputsFor(std::move(rig)).Build());
    t.worker_source = source_.capture.get();
    // The live path (issue 13): frames from the capture thread, results straight into a live run's
    // worker (live_feed.h), so capture -> solved -> streamed never waits for a UI frame.
    t.worker->set_on_tracked([feed = live_feed_](const TrackedFrame& tracked, double captured_s) {
      feed->Push(LiveMarkers(tracked, captured_s));
    });
    if (t.from_capture)
      t.tap_token = frame_tap_->Subscribe(
          [weak = std::weak_ptr<TrackWorker>(t.worker)](const StereoFrame& frame, double captured_s) {
            if (auto worker = weak.lock()) worker->SubmitFrame(frame.Clone(), captured_s);
          });
    t.worker->SetFrozen(t.frozen || !t.enabled);
    ++t.worker_revision;
    ++t.revision;
    log_.Info("tracking " + std::to_string(layout.size()) + " markers (" + layout.name + ") with " + t.rig_description);
    if (t.rig_is_fallback) log_.Warning("tracking uses " + t.rig_description);
  } catch (const std::exception& e) {
    t.error = e.what();
    ++t.revision;
    log_.Error(std::string("cannot start tracking: ") + e.what());
  }
}

void Session::SetTrackingFromCapture(bool from_capture) {
  if (tracking_.from_capture == from_capture) return;
  tracking_.from_capture = from_capture;
  DropTrackingWorker();  // the next frame builds it with the other feed
  ++tracking_.revision;
}

void Session::SetTrackingEnabled(bool enabled) {
  if (tracking_.enabled == enabled) return;
  tracking_.enabled = enabled;
  ++tracking_.revision;
  if (tracking_.worker) tracking_.worker->SetFrozen(tracking_.frozen || !enabled);  // the tap keeps delivering
}

Status Session::UseTrackingLayout(const std::string& path) {
  MarkerLayout layout;
  try {
    layout = path.empty() ? LoadDefaultTrackingLayout() : LoadTrackingLayout(path);
  } catch (const std::exception& e) {
    log_.Error(e.what());
    return {false, e.what()};
  }
  tracking_.layout = std::move(layout);
  tracking_.layout_path = path;
  tracking_.error.clear();
  DropTrackingWorker();
  ++tracking_.revision;
  log_.Info("marker layout " + tracking_.layout.name + " loaded");
  return {true, "marker layout " + tracking_.layout.name};
}

void Session::SetTrackerOptions(const TrackerOptions& options) {
  options.Check();
  tracking_.options = options;
  tracking_.error.clear();
  DropTrackingWorker();
  ++tracking_.revision;
}

void Session::SetTrackingFilter(const FilterSettings& filter) {
  tracking_.options.filter = filter;
  ++tracking_.revision;
  if (!tracking_.worker) return;
  tracking_.worker->Post([filter](MarkerTracker& tracker) {
    tracker.set_filter(filter);
    return std::string("temporal filter: ") + FilterKindName(filter.kind);
  });
}

void Session::ResetTrackingTemplate() {
  if (!tracking_.worker) return;
  tracking_.worker->Post([](MarkerTracker& tracker) {
    tracker.ResetTemplate();
    return std::string("template reset: automatic initialisation from the layout");
  });
}

void Session::LabelFromClicks(std::vector<Eigen::Vector2d> left_px, std::vector<Eigen::Vector2d> right_px) {
  if (!tracking_.worker) return;
  tracking_.worker->Post([left_px = std::move(left_px), right_px = std::move(right_px)](MarkerTracker& tracker) {
    if (auto error = tracker.InitialiseFromClicks(left_px, right_px, 10.0)) throw Error("labelling: " + *error);
    return std::string("template initialised from clicks");
  });
}

void Session::SetNeutralFrames(int frames) {
  tracking_.options.neutral_frames = std::max(1, frames);
  ++tracking_.revision;
}

void Session::CaptureNeutral(int frames) {
  SetNeutralFrames(frames);
  if (!tracking_.worker) return;
  frames = tracking_.options.neutral_frames;
  tracking_.worker->Post([frames](MarkerTracker& tracker) {
    tracker.CaptureNeutral(frames);
    return "recording the neutral over the next " + std::to_string(frames) + " frames";
  });
}

void Session::FreezeTracking(bool frozen) {
  if (tracking_.frozen != frozen) {
    tracking_.frozen = frozen;
    ++tracking_.revision;
  }
  if (tracking_.worker) tracking_.worker->SetFrozen(frozen || !tracking_.enabled);
}

void Session::RequestTrackingMasks(bool requested) {
  if (tracking_.worker) tracking_.worker->SetMaskRequested(requested);
}

void Session::RetryTracking() {
  tracking_.error.clear();
  ++tracking_.revision;
}

void Session::TrackFrame(const StereoFrame& frame, int64_t sequence, const perform::CaptureClock& clock) {
  TrackingPart& t = tracking_;
  t.clock = clock;
  if (!source_.capture || !frame.IsValid()) return;
  if (!t.worker && t.enabled && t.error.empty()) MakeTrackingWorker(frame);
  if (!t.worker || t.tap_token || !t.enabled || t.frozen || sequence == t.last_submitted_index) return;
  t.last_submitted_index = sequence;
  t.worker->SubmitFrame(frame.Clone());
}

// Once per Poll: the worker follows the colour predicate and the source; its messages go to the
// log and its newest result becomes the session's tracked markers (for Map and Perform).
void Session::PollTracking() {
  TrackingPart& t = tracking_;
  if (!source_.capture || (t.worker && t.worker_source != source_.capture.get())) DropTrackingWorker();
  if (!t.worker) return;
  if (t.colour_revision != colour_.revision) {
    t.colour_revision = colour_.revision;
    try {
      const ColourPredicate p = ColourInUse();
      const bool trained = colour_.predicate && colour_.trained && colour_.predicate->name() == "trained";
      t.worker->Post([p, trained](MarkerTracker& tracker) {
        tracker.set_predicate(p);
        return trained ? std::string() : "colour predicate: " + p.name();
      });
    } catch (const std::exception& e) {
      log_.Error(e.what());
    }
  }
  for (const TrackMessage& m : t.worker->TakeMessages()) {
    if (m.error)
      log_.Error(m.text);
    else
      log_.Info(m.text);
  }
  std::shared_ptr<const TrackSnapshot> s = t.worker->Snapshot();
  if (s == t.snapshot) return;
  const bool new_frame = s && s->has_frame && (!t.snapshot || s->serial != t.snapshot->serial) && !s->frozen;
  t.snapshot = s;
  ++t.revision;
  if (!new_frame) return;
  // The latest tracked frame for Map and Perform.
  const MarkerLayout& layout = t.layout;
  TrackedMarkers out = markers_;
  if (static_cast<int>(out.names.size()) != layout.size()) {
    out.names = layout.Names();
    out.anchors.clear();
    for (const LayoutMarker& m : layout.markers) out.anchors.push_back(m.anchor);
  }
  out.frame_index = s->result.index;
  out.time_s = s->result.time_s;  // the left image's capture timestamp (TrackedFrame::time_s)
  // The capture thread's stamp (FrameTap) when the frame came that way, else the preview clock's.
  out.capture_time_s = std::isfinite(s->capture_time_s) ? s->capture_time_s : t.clock.ToHost(s->result.time_s);
  out.in_camera_mm.assign(s->result.markers.size(), std::nullopt);
  out.in_head_mm.assign(s->result.markers.size(), std::nullopt);
  for (size_t i = 0; i < s->result.markers.size(); ++i) {
    const TrackedMarker& m = s->result.markers[i];
    if (m.status == MarkerStatus::kLost) continue;
    out.in_camera_mm[i] = m.point_in_left_mm;
    out.in_head_mm[i] = m.point_in_head_mm;
  }
  if (s->neutral_ready)
    out.neutral_in_head_mm = s->neutral_in_head;
  else
    out.neutral_in_head_mm.clear();
  PublishTrackedMarkers(std::move(out));
}

JobHandle Session::TrackTake(std::shared_ptr<StereoSource> source, double fallback_rate_hz,
                             std::shared_ptr<TrackedTake> out) {
  const std::string name = "Track the take";
  if (!rig_.rig) return jobs_.Finished(name, "no calibrated rig: calibrate or load one first");
  if (!source || !out) return jobs_.Finished(name, "no take to track");
  // What the tracker is built from, taken now; it is built after the take opened.
  auto inputs = std::make_shared<TrackerInputs>();
  try {
    *inputs = TrackerInputsFor(*rig_.rig);
  } catch (const std::exception& e) {
    return jobs_.Finished(name, e.what());
  }
  const bool smooth = tracking_.options.filter.kind == FilterKind::kCentred;
  const int half_window = tracking_.options.filter.centred_half_window;
  return jobs_.Submit(name, [source = std::move(source), out = std::move(out), inputs, fallback_rate_hz, smooth,
                             half_window](JobContext& context) {
    SourceStatus st = source->Open();
    if (!st.ok()) throw Error("cannot open the take: " + st.message);
    st = source->Start();
    if (!st.ok()) throw Error("cannot start the take: " + st.message);
    const bool keep_candidates = out->keep_candidates;
    *out = TrackedTake();  // a take tracked again starts afresh
    out->keep_candidates = keep_candidates;
    out->rate_hz = source->Info().rate_hz > 0 ? source->Info().rate_hz : fallback_rate_hz;
    out->names = inputs->layout.Names();
    const std::unique_ptr<MarkerTracker> tracker = inputs->Build();
    const int64_t expected = source->Info().frame_count;
    int64_t unreadable_after_init = 0;
    for (;;) {
      if (context.cancelled) return;
      StereoFrame frame;
      st = source->Read(&frame);
      if (st.code == SourceStatus::Code::kEndOfStream) break;
      const int64_t index = static_cast<int64_t>(out->frames.size());
      if (!st.ok()) {
        // A damaged frame of a recorded take (the source goes on after it) costs that frame only:
        // its markers are lost in the output, the tracker predicts across it. A source that cannot
        // go on, or a take that is mostly damaged, fails with what was read so far kept.
        const std::string what = "reading frame " + std::to_string(index) + ": " + st.message;
        if (!source->CanSeek() || st.code == SourceStatus::Code::kNotOpen) throw Error(what);
        ++out->unreadable_frames;
        if (out->unreadable_frames > std::max<int64_t>(10, expected / 4))
          throw Error(what + " (" + std::to_string(out->unreadable_frames) + " unreadable frames: giving up)");
        if (out->warnings.size() < 20)
          out->warnings.emplace_back(index, st.message + ": skipped, its markers are lost");
        out->frames.push_back(UnreadableFrame(index, out->frames, inputs->layout.size(), out->rate_hz));
        unreadable_after_init += out->frames.back().template_initialised;
        continue;
      }
      TrackedFrame f = tracker->Process(frame);
      if (f.template_initialised && out->first_initialised < 0) out->first_initialised = f.index;
      for (const std::string& w : f.warnings)
        if (out->warnings.size() < 20) out->warnings.emplace_back(f.index, w);
      if (!out->keep_candidates) {
        f.left_candidates.clear();
        f.right_candidates.clear();
      }
      out->frames.push_back(std::move(f));
      if (expected > 0) context.progress = std::min(0.95f, static_cast<float>(out->frames.size()) / expected);
    }
    if (out->frames.empty()) throw Error("the take has no frames");
    // A recorded take: zero-phase smoothing over the whole take (head frame).
    if (smooth) SmoothTakeZeroPhase(&out->frames, half_window);
    out->stats = tracker->stats();
    for (MarkerStats& m : out->stats) m.lost += unreadable_after_init;
    if (tracker->neutral().ready()) out->neutral_in_head_mm = tracker->neutral().neutral_in_head();
  });
}

}  // namespace facecap::session
