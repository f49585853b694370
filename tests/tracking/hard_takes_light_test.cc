// Issue 11 under light that changes: the clean take's motion under light ramping +-40 % with a
// 10-15 % colour cast in a random direction, noise 3; three seeds. Goals: see hard_take_runner.h.
#include "hard_take_runner.h"

namespace facecap {
namespace {

class HardTake_light : public ::testing::TestWithParam<uint64_t> {};

TEST_P(HardTake_light, MeetsTheIssueGoals) {
  if (!testing::HaveLayout()) GTEST_SKIP() << "no default layout";
  testing::CheckGoals(HardTakeKind::kLight, GetParam());
}

INSTANTIATE_TEST_SUITE_P(Seeds, HardTake_light, ::testing::Values(4u, 5u, 6u));

}  // namespace
}  // namespace facecap
