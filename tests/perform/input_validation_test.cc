// Integers in setup files are range-checked, never truncated (issue 15: a `vertex` of
// 1099511627776 became vertex 0), and the keyframe plan that bounds perform's memory.
#include <gtest/gtest.h>

#include "facecap/core/error.h"
#include "facecap/core/json_file.h"
#include "facecap/perform/keyframe_plan.h"
#include "facecap/perform/setup_file.h"

namespace facecap::perform {
namespace {

std::string ErrorOf(const nlohmann::json& j) {
  try {
    SetupFromJson(j, "s.json");
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST(SetupValidation, IntegersOutOfRangeAreRefusedNotTruncated) {
  nlohmann::json j = SetupToJson(SetupFile{});
  EXPECT_EQ(ErrorOf(j), "");
  j["correspondences"] = {
      {"markers", {{{"name", "chin"}, {"vertex", 12}}, {{"name", "nose"}, {"vertex", 1099511627776}}}}};
  const std::string vertex = ErrorOf(j);
  EXPECT_NE(vertex.find("correspondences.markers[1].vertex: 1099511627776 is outside [0, 2147483647]"),
            std::string::npos)
      << vertex;
  j["correspondences"]["markers"][1]["vertex"] = 18446744073709551615ull;
  EXPECT_NE(ErrorOf(j).find("markers[1].vertex: 18446744073709551615 is outside"), std::string::npos) << ErrorOf(j);
  j["correspondences"]["markers"][1]["vertex"] = 3.5;
  EXPECT_NE(ErrorOf(j).find("markers[1].vertex: must be a non-negative integer"), std::string::npos) << ErrorOf(j);
  j["correspondences"]["markers"][1]["vertex"] = 7;
  EXPECT_EQ(ErrorOf(j), "");
  const SetupFile s = SetupFromJson(j, "s.json");
  EXPECT_EQ(s.correspondences.VertexOf(1), 7);

  nlohmann::json version = SetupToJson(SetupFile{});
  version["version"] = 4294967297ll;  // would truncate to 1, the supported version
  EXPECT_NE(ErrorOf(version).find("version: 4294967297 is outside"), std::string::npos) << ErrorOf(version);
}

TEST(JsonInt, NormalDegenerateAndBad) {
  EXPECT_EQ(JsonInt(nlohmann::json(-3), "x"), -3);
  EXPECT_EQ(JsonInt(nlohmann::json(0), "x", 0, 0), 0);
  EXPECT_THROW(JsonInt(nlohmann::json(1), "x", 0, 0), Error);
  EXPECT_THROW(JsonInt(nlohmann::json("3"), "x"), Error);
  EXPECT_THROW(JsonInt(nlohmann::json(nullptr), "x"), Error);
  EXPECT_THROW(JsonInt(nlohmann::json(2147483648ll), "x"), Error);
}

TEST(KeyframePlan, EvenlySpacedWithFirstAndLast) {
  EXPECT_EQ(EvenlySpacedKeyframes(5, 0), (std::vector<int>{0, 1, 2, 3, 4}));
  EXPECT_EQ(EvenlySpacedKeyframes(5, 9), (std::vector<int>{0, 1, 2, 3, 4}));
  EXPECT_EQ(EvenlySpacedKeyframes(11, 3), (std::vector<int>{0, 5, 10}));
  EXPECT_EQ(EvenlySpacedKeyframes(18000, kDefaultMaxKeyframes).size(), static_cast<size_t>(kDefaultMaxKeyframes));
  EXPECT_EQ(EvenlySpacedKeyframes(18000, kDefaultMaxKeyframes).back(), 17999);
  EXPECT_EQ(EvenlySpacedKeyframes(7, 1), (std::vector<int>{0}));
  EXPECT_TRUE(EvenlySpacedKeyframes(0, 0).empty());
  EXPECT_THROW(EvenlySpacedKeyframes(-1, 0), Error);
  EXPECT_THROW(EvenlySpacedKeyframes(3, -2), Error);
}

}  // namespace
}  // namespace facecap::perform
