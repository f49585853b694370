// Issue 11 test helper: tracks a hard take (hard_takes.h) with several configurations and checks
// the goals (tests/tracking/hard_takes_*_test.cc, one ctest entry per kind of take).
#pragma once

#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>

#include "facecap/core/assets.h"
#include "facecap/tracking/colour_presets.h"
#include "facecap/tracking/hard_takes.h"
#include "facecap/tracking/marker_tracker.h"
#include "facecap/tracking/take_evaluation.h"
#include "facecap/tracking/take_smoother.h"

namespace facecap::testing {

inline bool HaveLayout() { return std::filesystem::exists(AssetPath("markers/default_12.json")); }

// Tracks one take with each configuration (frames rendered once), scores each. A configuration
// whose filter is kCentred is smoothed over the take afterwards, as `facecap track` does.
inline std::vector<TakeScore> TrackTake(const HardTake& take, const std::vector<TrackerOptions>& configs) {
  const ColourPredicate blue = ColourPredicate::LoadPresetOrFile("blue");
  std::vector<std::unique_ptr<MarkerTracker>> trackers;
  for (const TrackerOptions& o : configs)
    trackers.push_back(std::make_unique<MarkerTracker>(take.subject->rig(), take.layout, blue, o));
  std::vector<std::vector<TrackedFrame>> tracked(configs.size());
  std::vector<SyntheticTruth> truth;
  for (int f = 0; f < take.frames; ++f) {
    SyntheticFrame sf = take.subject->Render(f);
    for (size_t c = 0; c < configs.size(); ++c) {
      TrackedFrame out = trackers[c]->Process(sf.frame);
      out.left_candidates.clear();
      out.right_candidates.clear();
      tracked[c].push_back(std::move(out));
    }
    truth.push_back(std::move(sf.truth));
  }
  std::vector<TakeScore> out;
  for (size_t c = 0; c < configs.size(); ++c) {
    if (configs[c].filter.kind == FilterKind::kCentred)
      SmoothTakeZeroPhase(&tracked[c], configs[c].filter.centred_half_window);
    TakeEvaluator e;
    for (int f = 0; f < take.frames; ++f) e.Add(tracked[c][f], truth[f]);
    out.push_back(e.Score());
  }
  return out;
}

inline TrackerOptions Offline() {
  TrackerOptions o;
  o.filter.kind = FilterKind::kCentred;
  return o;
}

inline void Report(HardTakeKind kind, uint64_t seed, const HardTake& take, const std::vector<TakeScore>& s,
                   const std::vector<std::string>& names) {
  std::printf("%s seed %llu (%s)\n", HardTakeKindName(kind), static_cast<unsigned long long>(seed),
              take.description.c_str());
  for (size_t c = 0; c < s.size(); ++c)
    std::printf("  %-8s %s\n           per marker error/bias mm: %s\n", names[c].c_str(), s[c].Summary().c_str(),
                s[c].MarkerSummary().c_str());
}

// The goals with the defaults (`facecap track`: the zero-phase smoother; live: One Euro).
// The paper's configuration is measured beside them by bench/tracking_bench.cc (BM_HardTake), not
// here: the tests stay short.
inline void CheckGoals(HardTakeKind kind, uint64_t seed) {
  const HardTake take = MakeHardTake(kind, seed);
  const auto s = TrackTake(take, {TrackerOptions{}, Offline()});
  Report(kind, seed, take, s, {"live", "track"});
  const TakeScore& live = s[0];
  const TakeScore& track = s[1];
  ::testing::Test::RecordProperty("coverage", std::to_string(track.coverage()));
  ::testing::Test::RecordProperty("error_mm", std::to_string(track.mean_error_mm));
  ::testing::Test::RecordProperty("swaps", std::to_string(track.swapped_marker_frames));
  ::testing::Test::RecordProperty("min_score_ratio", std::to_string(track.min_colour_score_ratio));
  ASSERT_GT(track.frames, take.frames / 2);
  // The goals.
  struct Goal {
    int max_swaps = 0, max_hidden_tracked = 0;
    double min_coverage = 0, max_error_mm = 0;
  } goal;
  switch (kind) {
    case HardTakeKind::kClean: goal = {0, 0, 0.99, 0.2}; break;
    case HardTakeKind::kHand: goal = {0, 0, 0.99, 0.3}; break;
    case HardTakeKind::kFastLightNoiseHand: goal = {0, 0, 0.98, 0.4}; break;
    case HardTakeKind::kLight: goal = {0, 0, 0.99, 0.3}; break;
  }
  // The clean seed 1 take's mouth corner sits on the lip's lit edge beside the mouth's crease, part-
  // hidden by the lip (the cut-sticker centre, cut_blob.h, took the take from 0.222 to 0.211 mm; the
  // shaded rim model, DetectionOptions::shaded_background, to 0.173 mm: docs/benchmarks.md, "Issue 11
  // (session 9)"): held to the measured level, so a regression fails.
  if (kind == HardTakeKind::kClean && seed == 1) goal.max_error_mm = 0.18;
  for (const TakeScore* t : {&track, &live}) {
    EXPECT_LE(t->swapped_marker_frames, goal.max_swaps);
    EXPECT_LE(t->hidden_reported_tracked, goal.max_hidden_tracked);
    EXPECT_GE(t->coverage(), goal.min_coverage);
  }
  EXPECT_LE(track.mean_error_mm, goal.max_error_mm);
}

}  // namespace facecap::testing
