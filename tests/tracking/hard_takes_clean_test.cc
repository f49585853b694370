// Issue 11 on a clean take: head turning +-14 deg, smile, brows, jaw; three seeds (other heads, stickers off
// the layout). Goals: see hard_take_runner.h.
#include "hard_take_runner.h"

namespace facecap {
namespace {

class HardTake_clean : public ::testing::TestWithParam<uint64_t> {};

TEST_P(HardTake_clean, MeetsTheIssueGoals) {
  if (!testing::HaveLayout()) GTEST_SKIP() << "no default layout";
  testing::CheckGoals(HardTakeKind::kClean, GetParam());
}

INSTANTIATE_TEST_SUITE_P(Seeds, HardTake_clean, ::testing::Values(1u, 2u, 3u));

}  // namespace
}  // namespace facecap
