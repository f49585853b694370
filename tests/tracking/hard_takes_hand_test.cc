// Issue 11 on a skin-coloured hand crossing part of the face for 5-30 frames; three seeds (other heads,
// stickers off the layout). Goals: see hard_take_runner.h.
#include "hard_take_runner.h"

namespace facecap {
namespace {

class HardTake_hand : public ::testing::TestWithParam<uint64_t> {};

TEST_P(HardTake_hand, MeetsTheIssueGoals) {
  if (!testing::HaveLayout()) GTEST_SKIP() << "no default layout";
  testing::CheckGoals(HardTakeKind::kHand, GetParam());
}

INSTANTIATE_TEST_SUITE_P(Seeds, HardTake_hand, ::testing::Values(1u, 2u, 3u));

}  // namespace
}  // namespace facecap
