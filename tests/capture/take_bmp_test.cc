// Raw BMP takes (issue 15: lossless recording at 3x a camera's rate on one core): written,
// named and read back bit for bit like PNG takes; a bad format is refused with its name.
#include <gtest/gtest.h>

#include <filesystem>
#include <random>

#include "facecap/capture/take_format.h"
#include "facecap/capture/take_source.h"
#include "facecap/capture/take_writer.h"
#include "facecap/core/error.h"
#include "test_util.h"

namespace facecap {
namespace {

StereoFrame NoisyFrame(int i) {
  StereoFrame f;
  std::mt19937 rng(static_cast<uint32_t>(77 + i));
  f.left.create(30, 41, CV_8UC3);  // an odd width: BMP rows are padded to 4 bytes
  f.right.create(30, 41, CV_8UC3);
  for (auto* m : {&f.left, &f.right})
    for (auto it = m->begin<cv::Vec3b>(); it != m->end<cv::Vec3b>(); ++it)
      *it = cv::Vec3b(rng() & 255, rng() & 255, rng() & 255);
  f.index = i;
  f.left_time_s = f.right_time_s = i / 30.0;
  return f;
}

TEST(TakeBmp, RawFramesRoundTripBitExact) {
  const std::string dir = testing::ScratchDir("take_bmp") + "/take";
  TakeMetadata meta;
  meta.width_px = 41;
  meta.height_px = 30;
  meta.rate_hz = 30;
  TakeWriterOptions options{dir};
  options.image_format = "bmp";
  options.block_when_full = true;
  TakeWriter writer(options, meta);
  writer.Open();
  for (int i = 0; i < 4; ++i) ASSERT_TRUE(writer.Push(NoisyFrame(i)));
  const TakeWriterStats stats = writer.Close();
  ASSERT_FALSE(stats.failed) << stats.error;
  EXPECT_TRUE(std::filesystem::exists(dir + "/left/000003.bmp"));
  EXPECT_FALSE(std::filesystem::exists(dir + "/left/000003.png"));
  EXPECT_EQ(ReadTakeMetadata(dir).image_format, "bmp");
  TakeSource source(dir);
  ASSERT_TRUE(source.Open().ok());
  EXPECT_EQ(source.Info().frame_count, 4);
  ASSERT_TRUE(source.Start().ok());
  for (int i = 0; i < 4; ++i) {
    StereoFrame f;
    ASSERT_TRUE(source.Read(&f).ok()) << i;
    const StereoFrame want = NoisyFrame(i);
    EXPECT_EQ(cv::norm(f.left, want.left, cv::NORM_INF), 0) << i;
    EXPECT_EQ(cv::norm(f.right, want.right, cv::NORM_INF), 0) << i;
  }
}

TEST(TakeBmp, UnknownFormatsAreRefused) {
  TakeWriterOptions options{testing::ScratchDir("take_bmp_bad") + "/take"};
  options.image_format = "jpg";  // lossy: never for a take
  try {
    options.Check();
    ADD_FAILURE() << "jpg must be refused";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("image_format must be \"png\" or \"bmp\", not \"jpg\""), std::string::npos)
        << e.what();
  }
  TakeMetadata meta;
  meta.width_px = meta.height_px = 8;
  nlohmann::json j = TakeMetadataToJson(meta);
  EXPECT_EQ(j["image_format"], "png");
  j["image_format"] = "tiff";
  EXPECT_THROW(TakeMetadataFromJson(j, "take.json"), Error);
  EXPECT_EQ(TakeImagePath("d", false, 12, "bmp"), "d/right/000012.bmp");
  EXPECT_EQ(TakeImagePath("d", true, 12), "d/left/000012.png");
}

}  // namespace
}  // namespace facecap
