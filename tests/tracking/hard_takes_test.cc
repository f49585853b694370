// Issue 11: the tracker on harder, varied takes (hard_takes.h) it has never seen, several seeds,
// scored against the truth (take_evaluation.h): swaps, coverage of the visible marker-frames,
// hidden markers reported tracked, mean error after one rigid alignment over the take.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>

#include "facecap/core/assets.h"
#include "facecap/tracking/colour_presets.h"
#include "facecap/tracking/hard_takes.h"
#include "facecap/tracking/marker_tracker.h"
#include "facecap/tracking/take_evaluation.h"

namespace facecap {
namespace {

bool HaveLayout() { return std::filesystem::exists(AssetPath("markers/default_12.json")); }

// Tracks one take with each configuration (frames rendered once), scores each.
std::vector<TakeScore> TrackTake(const HardTake& take, const std::vector<TrackerOptions>& configs) {
  const ColourPredicate blue = ColourPredicate::LoadPresetOrFile("blue");
  std::vector<std::unique_ptr<MarkerTracker>> trackers;
  for (const TrackerOptions& o : configs)
    trackers.push_back(std::make_unique<MarkerTracker>(take.subject->rig(), take.layout, blue, o));
  std::vector<TakeEvaluator> eval(configs.size());
  for (int f = 0; f < take.frames; ++f) {
    const SyntheticFrame sf = take.subject->Render(f);
    for (size_t c = 0; c < configs.size(); ++c) eval[c].Add(trackers[c]->Process(sf.frame), sf.truth);
  }
  std::vector<TakeScore> out;
  for (const auto& e : eval) out.push_back(e.Score());
  return out;
}


void Report(HardTakeKind kind, uint64_t seed, const HardTake& take, const std::vector<TakeScore>& s,
            const std::vector<std::string>& names) {
  std::printf("%s seed %llu (%s)\n", HardTakeKindName(kind), static_cast<unsigned long long>(seed),
              take.description.c_str());
  for (size_t c = 0; c < s.size(); ++c) std::printf("  %-8s %s\n", names[c].c_str(), s[c].Summary().c_str());
}

class HardTakes : public ::testing::TestWithParam<std::tuple<HardTakeKind, uint64_t>> {};

TEST_P(HardTakes, Baseline) {
  if (!HaveLayout()) GTEST_SKIP() << "no default layout";
  const auto [kind, seed] = GetParam();
  const HardTake take = MakeHardTake(kind, seed);
  TrackerOptions live;  // defaults
  TrackerOptions raw;
  raw.filter.kind = FilterKind::kNone;
  const auto s = TrackTake(take, {TrackerOptions::Paper(), live, raw});
  Report(kind, seed, take, s, {"paper", "live", "raw"});
}

INSTANTIATE_TEST_SUITE_P(Seeds, HardTakes,
                         ::testing::Combine(::testing::Values(HardTakeKind::kClean, HardTakeKind::kHand,
                                                              HardTakeKind::kFastLightNoiseHand),
                                            ::testing::Values(1u, 2u, 3u)));

}  // namespace
}  // namespace facecap
