#include "facecap/tracking/colour_predicate.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "facecap/core/error.h"
#include "facecap/tracking/colour_presets.h"

namespace facecap {
namespace {

TEST(ColourPredicate, TrainsSeparableSamples) {
  const auto pos = SyntheticStickerSamples(StickerColour::kBlue, 4000, 1);
  const auto neg = SyntheticBackgroundSamples(12000, 2);
  ColourSeparability sep;
  const ColourPredicate pred = ColourPredicate::Train(pos, neg, {}, &sep);
  EXPECT_TRUE(pred.IsTrained());
  EXPECT_EQ(sep.positive_count, 4000);
  EXPECT_EQ(sep.negative_count, 12000);
  EXPECT_GT(sep.recall, 0.98);
  EXPECT_LT(sep.false_positive_rate, 0.002);
  EXPECT_GT(sep.precision, 0.99);
  EXPECT_LT(sep.bhattacharyya, 0.05);
  // Held-out samples generalise.
  const ColourSeparability held =
      pred.Evaluate(SyntheticStickerSamples(StickerColour::kBlue, 4000, 9), SyntheticBackgroundSamples(12000, 10));
  EXPECT_GT(held.recall, 0.97);
  EXPECT_LT(held.false_positive_rate, 0.003);
  // Brightness separation: a dark blue and a bright blue both pass, black does not.
  EXPECT_TRUE(pred.Accepts(cv::Vec3b(110, 50, 15)));
  EXPECT_TRUE(pred.Accepts(cv::Vec3b(235, 110, 30)));
  EXPECT_FALSE(pred.Accepts(cv::Vec3b(3, 1, 0)));
  EXPECT_FALSE(pred.Accepts(cv::Vec3b(120, 150, 205)));  // skin
}

TEST(ColourPredicate, OverlappingSamplesReportPoorSeparability) {
  // Degenerate: the same distribution as positive and negative.
  const auto a = SyntheticBackgroundSamples(5000, 3);
  const auto b = SyntheticBackgroundSamples(5000, 4);
  ColourSeparability sep;
  ColourPredicate::Train(a, b, {}, &sep);
  EXPECT_GT(sep.bhattacharyya, 0.9);
  EXPECT_LT(sep.precision, 0.75);
}

TEST(ColourPredicate, BadInputThrows) {
  const std::vector<cv::Vec3b> some = {cv::Vec3b(200, 90, 20)};
  EXPECT_THROW(ColourPredicate::Train({}, some), Error);
  EXPECT_THROW(ColourPredicate::Train(some, {}), Error);
  EXPECT_THROW(ColourPredicate::Train({cv::Vec3b(1, 2, 3)}, some), Error);  // all too dark
  ColourTrainingOptions bad;
  bad.accept_score = 1.5;
  EXPECT_THROW(ColourPredicate::Train(some, some, bad), Error);
  EXPECT_FALSE(ColourPredicate().IsTrained());
  EXPECT_FALSE(ColourPredicate().Accepts(cv::Vec3b(200, 90, 20)));
}

TEST(ColourPredicate, JsonRoundTripKeepsTheTable) {
  const ColourPredicate pred = TrainPresetPredicate(StickerColour::kGreen);
  const std::string dir = std::string(FACECAP_TEST_TMP) + "/tracking";
  std::filesystem::create_directories(dir);
  const std::string path = dir + "/green.json";
  pred.Save(path);
  const ColourPredicate back = ColourPredicate::Load(path);
  EXPECT_EQ(back.name(), "green");
  EXPECT_EQ(back.min_brightness(), pred.min_brightness());
  EXPECT_EQ(0, std::memcmp(back.Lut(), pred.Lut(), 1 << 15));

  nlohmann::json j = pred.ToJson();
  j["bins"] = 16;
  EXPECT_THROW(ColourPredicate::FromJson(j, "x.json"), Error);
  j = pred.ToJson();
  j["table"][3] = nlohmann::json::array({1, 2});
  EXPECT_THROW(ColourPredicate::FromJson(j, "x.json"), Error);
  j = pred.ToJson();
  j.erase("min_brightness");
  EXPECT_THROW(ColourPredicate::FromJson(j, "x.json"), Error);
  EXPECT_THROW(ColourPredicate::Load(dir + "/does_not_exist.json"), Error);
  { std::ofstream(dir + "/broken.json") << "{ not json"; }
  EXPECT_THROW(ColourPredicate::Load(dir + "/broken.json"), Error);
}

TEST(ColourPredicate, ShippedPresetsSeparateTheirColour) {
  for (StickerColour c : {StickerColour::kBlue, StickerColour::kGreen, StickerColour::kRed, StickerColour::kYellow}) {
    const std::string name = StickerColourName(c);
    const std::string path = std::string(FACECAP_SOURCE_DIR) + "/assets/colours/" + name + ".json";
    if (!std::filesystem::exists(path)) GTEST_SKIP() << "preset " << path << " not generated yet";
    const ColourPredicate pred = ColourPredicate::LoadPresetOrFile(name);
    const ColourSeparability s =
        pred.Evaluate(SyntheticStickerSamples(c, 3000, 42), SyntheticBackgroundSamples(9000, 43));
    EXPECT_GT(s.recall, 0.95) << name;
    EXPECT_LT(s.false_positive_rate, 0.01) << name;
    // Presets do not confuse one sticker colour with another.
    for (StickerColour other :
         {StickerColour::kBlue, StickerColour::kGreen, StickerColour::kRed, StickerColour::kYellow}) {
      if (other == c) continue;
      EXPECT_FALSE(pred.Accepts(StickerNominalBgr(other))) << name << " accepts " << StickerColourName(other);
    }
  }
  EXPECT_THROW(ColourPredicate::LoadPresetOrFile("purple_nonexistent"), Error);
}

TEST(ColourPredicate, MaskAndSamplesUnderMask) {
  cv::Mat img(4, 5, CV_8UC3, cv::Scalar(120, 150, 205));
  img.at<cv::Vec3b>(1, 2) = cv::Vec3b(200, 90, 25);
  const ColourPredicate pred = TrainPresetPredicate(StickerColour::kBlue);
  const cv::Mat mask = pred.Mask(img);
  EXPECT_EQ(cv::countNonZero(mask), 1);
  EXPECT_GT(mask.at<uint8_t>(1, 2), 0);
  const auto samples = SamplesUnderMask(img, mask);
  ASSERT_EQ(samples.size(), 1u);
  EXPECT_EQ(samples[0], cv::Vec3b(200, 90, 25));
  EXPECT_THROW(SamplesUnderMask(img, cv::Mat(3, 3, CV_8UC1)), Error);
  EXPECT_THROW(pred.Mask(cv::Mat(3, 3, CV_8UC1)), Error);
}

}  // namespace
}  // namespace facecap
