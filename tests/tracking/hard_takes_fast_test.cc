// Issue 11 on fast turns (2-2.5 rad/s, +-35 deg), light +-40 % with a cast, noise 4-5, motion blur and a
// hand; six seeds (other heads, stickers off the layout). Goals: see hard_take_runner.h.
#include "hard_take_runner.h"

namespace facecap {
namespace {

class HardTake_fast : public ::testing::TestWithParam<uint64_t> {};

TEST_P(HardTake_fast, MeetsTheIssueGoals) {
  if (!testing::HaveLayout()) GTEST_SKIP() << "no default layout";
  testing::CheckGoals(HardTakeKind::kFastLightNoiseHand, GetParam());
}

INSTANTIATE_TEST_SUITE_P(Seeds, HardTake_fast, ::testing::Values(1u, 2u, 3u, 4u, 5u, 6u));

}  // namespace
}  // namespace facecap
