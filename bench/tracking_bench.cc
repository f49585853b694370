// Tracking speed (issue 6): full-image detection of a 640x480 stereo pair, region-only detection
// around the 12 template markers, each beside OpenCV's SimpleBlobDetector on the same frames
// (run on the colour predicate's score image, so both see the same colour evidence), and the whole
// tracking stage per frame. Recall and centroid error against the virtual subject's truth are
// reported as counters (recall = detected visible markers / visible markers, within 1.5 px).
#include <benchmark/benchmark.h>

#include <filesystem>
#include <map>
#include <opencv2/features2d.hpp>

#include "facecap/capture/marker_layout.h"
#include "facecap/capture/synthetic_subject.h"
#include "facecap/capture/test_head_mesh.h"
#include "facecap/core/assets.h"
#include "facecap/core/mesh_io.h"
#include "facecap/tracking/colour_presets.h"
#include "facecap/tracking/hard_takes.h"
#include "facecap/tracking/marker_tracker.h"
#include "facecap/tracking/take_evaluation.h"
#include "facecap/tracking/take_smoother.h"

namespace facecap {
namespace {

const std::string kAssets = facecap::AssetsDirectory();

struct Data {
  std::unique_ptr<SyntheticSubject> subject;
  std::vector<SyntheticFrame> frames;
  ColourPredicate predicate = TrainPresetPredicate(StickerColour::kBlue);
  MarkerLayout layout;
};

const Data& GetData() {
  static const Data data = [] {
    Data d;
    const std::string face = kAssets + "/faces/default_face.obj";
    Mesh mesh = std::filesystem::exists(face) ? LoadMesh(face, {MeshUnits::kMillimetres}) : MakeTestHead();
    d.subject =
        std::make_unique<SyntheticSubject>(std::move(mesh), LoadMarkerLayout(kAssets + "/markers/default_12.json"));
    for (int f = 0; f < 8; ++f) d.frames.push_back(d.subject->Render(f));
    d.layout = LoadTrackingLayout(kAssets + "/markers/default_12.json");
    return d;
  }();
  return data;
}

std::vector<cv::Rect> Regions(const std::vector<MarkerTruth>& truth, bool left, int half = 24) {
  std::vector<cv::Rect> r;
  for (const auto& t : truth) {
    const Eigen::Vector2d p = left ? t.left.pixel : t.right.pixel;
    r.emplace_back(static_cast<int>(p.x()) - half, static_cast<int>(p.y()) - half, 2 * half + 1, 2 * half + 1);
  }
  return r;
}

// Recall and mean centroid error (px) of candidate centres against the visible truth markers.
void Score(const std::vector<Eigen::Vector2d>& found, const std::vector<MarkerTruth>& truth, bool left, double* hits,
           double* visible, double* err_sum) {
  for (const auto& t : truth) {
    const MarkerView& v = left ? t.left : t.right;
    if (!v.visible) continue;
    ++*visible;
    double best = 1e9;
    for (const auto& c : found) best = std::min(best, (c - v.pixel).norm());
    if (best <= 1.5) ++*hits, *err_sum += best;
  }
}

void Report(benchmark::State& state, double hits, double visible, double err_sum) {
  state.counters["recall"] = visible > 0 ? hits / visible : 0;
  state.counters["centroid_err_px"] = hits > 0 ? err_sum / hits : 0;
}

void BM_DetectFullStereo(benchmark::State& state) {
  const Data& d = GetData();
  DetectionOptions opt;
  opt.search_step = static_cast<int>(state.range(0));
  MarkerDetector detector(opt);
  double hits = 0, visible = 0, err = 0;
  for (const auto& f : d.frames) {
    std::vector<Eigen::Vector2d> l, r;
    for (const auto& c : detector.Detect(f.frame.left, d.predicate)) l.push_back(c.centre_px);
    for (const auto& c : detector.Detect(f.frame.right, d.predicate)) r.push_back(c.centre_px);
    Score(l, f.truth.markers, true, &hits, &visible, &err);
    Score(r, f.truth.markers, false, &hits, &visible, &err);
  }
  size_t i = 0;
  for (auto _ : state) {
    const auto& f = d.frames[i++ % d.frames.size()];
    benchmark::DoNotOptimize(detector.Detect(f.frame.left, d.predicate));
    benchmark::DoNotOptimize(detector.Detect(f.frame.right, d.predicate));
  }
  Report(state, hits, visible, err);
}
BENCHMARK(BM_DetectFullStereo)->Arg(3)->Arg(2)->Unit(benchmark::kMicrosecond);

void BM_DetectRegionsStereo(benchmark::State& state) {
  const Data& d = GetData();
  MarkerDetector detector;
  double hits = 0, visible = 0, err = 0;
  for (const auto& f : d.frames) {
    std::vector<Eigen::Vector2d> l, r;
    for (const auto& c : detector.DetectInRegions(f.frame.left, d.predicate, Regions(f.truth.markers, true)))
      l.push_back(c.centre_px);
    for (const auto& c : detector.DetectInRegions(f.frame.right, d.predicate, Regions(f.truth.markers, false)))
      r.push_back(c.centre_px);
    Score(l, f.truth.markers, true, &hits, &visible, &err);
    Score(r, f.truth.markers, false, &hits, &visible, &err);
  }
  std::vector<std::vector<cv::Rect>> rl, rr;
  for (const auto& f : d.frames)
    rl.push_back(Regions(f.truth.markers, true)), rr.push_back(Regions(f.truth.markers, false));
  size_t i = 0;
  for (auto _ : state) {
    const size_t k = i++ % d.frames.size();
    benchmark::DoNotOptimize(detector.DetectInRegions(d.frames[k].frame.left, d.predicate, rl[k]));
    benchmark::DoNotOptimize(detector.DetectInRegions(d.frames[k].frame.right, d.predicate, rr[k]));
  }
  Report(state, hits, visible, err);
}
BENCHMARK(BM_DetectRegionsStereo)->Unit(benchmark::kMicrosecond);

cv::Ptr<cv::SimpleBlobDetector> MakeBlobDetector() {
  cv::SimpleBlobDetector::Params p;
  p.filterByColor = true;
  p.blobColor = 255;
  p.minThreshold = 60;
  p.maxThreshold = 255;
  p.thresholdStep = 60;
  p.minRepeatability = 1;
  p.minDistBetweenBlobs = 3;
  p.filterByArea = true;
  p.minArea = 3;
  p.maxArea = 4000;
  p.filterByCircularity = false;
  p.filterByConvexity = false;
  p.filterByInertia = true;
  p.minInertiaRatio = 0.04f;  // elongation up to 5, as facecap's gate
  return cv::SimpleBlobDetector::create(p);
}

std::vector<Eigen::Vector2d> Blobs(cv::SimpleBlobDetector& sbd, const ColourPredicate& pred, const cv::Mat& bgr,
                                   const std::vector<cv::Rect>* regions) {
  std::vector<Eigen::Vector2d> out;
  std::vector<cv::KeyPoint> kp;
  if (!regions) {
    sbd.detect(pred.Mask(bgr), kp);
    for (const auto& k : kp) out.emplace_back(k.pt.x, k.pt.y);
    return out;
  }
  const cv::Rect image(0, 0, bgr.cols, bgr.rows);
  for (const cv::Rect& r0 : *regions) {
    const cv::Rect r = r0 & image;
    sbd.detect(pred.Mask(bgr(r)), kp);
    for (const auto& k : kp) out.emplace_back(k.pt.x + r.x, k.pt.y + r.y);
  }
  return out;
}

void BM_SimpleBlobDetectorFullStereo(benchmark::State& state) {
  const Data& d = GetData();
  auto sbd = MakeBlobDetector();
  double hits = 0, visible = 0, err = 0;
  for (const auto& f : d.frames) {
    Score(Blobs(*sbd, d.predicate, f.frame.left, nullptr), f.truth.markers, true, &hits, &visible, &err);
    Score(Blobs(*sbd, d.predicate, f.frame.right, nullptr), f.truth.markers, false, &hits, &visible, &err);
  }
  size_t i = 0;
  for (auto _ : state) {
    const auto& f = d.frames[i++ % d.frames.size()];
    benchmark::DoNotOptimize(Blobs(*sbd, d.predicate, f.frame.left, nullptr));
    benchmark::DoNotOptimize(Blobs(*sbd, d.predicate, f.frame.right, nullptr));
  }
  Report(state, hits, visible, err);
}
BENCHMARK(BM_SimpleBlobDetectorFullStereo)->Unit(benchmark::kMicrosecond);

void BM_SimpleBlobDetectorRegionsStereo(benchmark::State& state) {
  const Data& d = GetData();
  auto sbd = MakeBlobDetector();
  std::vector<std::vector<cv::Rect>> rl, rr;
  for (const auto& f : d.frames)
    rl.push_back(Regions(f.truth.markers, true)), rr.push_back(Regions(f.truth.markers, false));
  double hits = 0, visible = 0, err = 0;
  for (size_t k = 0; k < d.frames.size(); ++k) {
    Score(Blobs(*sbd, d.predicate, d.frames[k].frame.left, &rl[k]), d.frames[k].truth.markers, true, &hits, &visible,
          &err);
    Score(Blobs(*sbd, d.predicate, d.frames[k].frame.right, &rr[k]), d.frames[k].truth.markers, false, &hits, &visible,
          &err);
  }
  size_t i = 0;
  for (auto _ : state) {
    const size_t k = i++ % d.frames.size();
    benchmark::DoNotOptimize(Blobs(*sbd, d.predicate, d.frames[k].frame.left, &rl[k]));
    benchmark::DoNotOptimize(Blobs(*sbd, d.predicate, d.frames[k].frame.right, &rr[k]));
  }
  Report(state, hits, visible, err);
}
BENCHMARK(BM_SimpleBlobDetectorRegionsStereo)->Unit(benchmark::kMicrosecond);

// The whole stage per frame once the template is initialised: region detection in both views,
// assignment, epipolar check, triangulation, filter, head frame, neutral and divergences.
// Arg 0: the paper's configuration (per-view labels, mean3 on camera-frame positions; the stage as
// before issue 11); 1: the defaults (3D body-model labels, head-frame One Euro).
void BM_TrackingStagePerFrame(benchmark::State& state) {
  const Data& d = GetData();
  TrackerOptions opt = state.range(0) == 0 ? TrackerOptions::Paper() : TrackerOptions{};
  opt.neutral_frames = 4;
  MarkerTracker tracker(d.subject->rig(), d.layout, d.predicate, opt);
  // Frames rendered 3 apart: cycle forward and back so consecutive frames stay close.
  std::vector<size_t> order;
  for (size_t k = 0; k < d.frames.size(); ++k) order.push_back(k);
  for (size_t k = d.frames.size() - 1; k-- > 1;) order.push_back(k);
  double t = 0;
  for (size_t k : order) tracker.Process(d.frames[k].frame.left, d.frames[k].frame.right, 0, t += 0.1);
  size_t i = 0;
  int64_t tracked = 0, total = 0;
  for (auto _ : state) {
    const size_t k = order[i++ % order.size()];
    const TrackedFrame out = tracker.Process(d.frames[k].frame.left, d.frames[k].frame.right, 0, t += 0.1);
    for (const auto& m : out.markers) tracked += m.status == MarkerStatus::kTracked, ++total;
  }
  state.counters["tracked_fraction"] = total ? static_cast<double>(tracked) / total : 0;
}
BENCHMARK(BM_TrackingStagePerFrame)->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);

// Issue 11: a hard take (hard_takes.h, seed 1; rendered once) tracked whole per iteration with the
// paper's configuration (0: mean3, per-view labels), the live default (1: One Euro, 3D labels) or
// `facecap track`'s default (2: + the zero-phase smoother). Time per frame of the tracking stage
// (and the smoother) and the take's score as counters.
const std::vector<SyntheticFrame>& HardTakeFrames(HardTakeKind kind, HardTake* take_out) {
  static std::map<int, std::pair<HardTake, std::vector<SyntheticFrame>>> cache;
  auto it = cache.find(static_cast<int>(kind));
  if (it == cache.end()) {
    HardTake take = MakeHardTake(kind, 1, 120);
    std::vector<SyntheticFrame> frames;
    for (int f = 0; f < take.frames; ++f) frames.push_back(take.subject->Render(f));
    it = cache.emplace(static_cast<int>(kind), std::make_pair(std::move(take), std::move(frames))).first;
  }
  *take_out = it->second.first;
  return it->second.second;
}

void BM_HardTake(benchmark::State& state) {
  const auto kind = static_cast<HardTakeKind>(state.range(0));
  const int config = static_cast<int>(state.range(1));
  HardTake take;
  const std::vector<SyntheticFrame>& frames = HardTakeFrames(kind, &take);
  TrackerOptions opt = config == 0 ? TrackerOptions::Paper() : TrackerOptions{};
  if (config == 2) opt.filter.kind = FilterKind::kCentred;
  const ColourPredicate blue = ColourPredicate::LoadPresetOrFile("blue");
  TakeScore score;
  for (auto _ : state) {
    MarkerTracker tracker(take.subject->rig(), take.layout, blue, opt);
    std::vector<TrackedFrame> out;
    for (const SyntheticFrame& f : frames) {
      out.push_back(tracker.Process(f.frame));
      out.back().left_candidates.clear();
      out.back().right_candidates.clear();
    }
    if (config == 2) SmoothTakeZeroPhase(&out, opt.filter.centred_half_window);
    state.PauseTiming();
    TakeEvaluator e;
    for (size_t f = 0; f < frames.size(); ++f) e.Add(out[f], frames[f].truth);
    score = e.Score();
    state.ResumeTiming();
  }
  state.SetItemsProcessed(state.iterations() * static_cast<int64_t>(frames.size()));
  state.SetLabel(std::string(HardTakeKindName(kind)) + (config == 0 ? " paper" : config == 1 ? " live" : " track"));
  state.counters["error_mm"] = score.mean_error_mm;
  state.counters["raw_error_mm"] = score.raw_mean_error_mm;
  state.counters["coverage"] = score.coverage();
  state.counters["swaps"] = score.swapped_marker_frames;
  state.counters["hidden_tracked"] = score.hidden_reported_tracked;
  state.counters["us_per_frame"] = benchmark::Counter(
      static_cast<double>(frames.size()), benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
}
BENCHMARK(BM_HardTake)->ArgsProduct({{0, 1, 2}, {0, 1, 2}})->Unit(benchmark::kMillisecond)->Iterations(3);

}  // namespace
}  // namespace facecap
