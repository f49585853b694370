// IIDC without hardware: pixel format conversion, mode/rate/feature mapping, and the error path
// of opening with no Firewire bus or cameras.
#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

#include "facecap/capture/dc1394_source.h"
#include "facecap/capture/iidc_format.h"
#include "facecap/core/error.h"

namespace facecap {
namespace {

TEST(IidcFormatTest, Rgb8AndMono8ToBgr) {
  const uint8_t rgb[] = {10, 20, 30, 200, 100, 0};  // 2x1
  cv::Mat bgr;
  ConvertIidcToBgr(rgb, sizeof rgb, 2, 1, IidcColorCoding::kRgb8, &bgr);
  EXPECT_EQ(bgr.at<cv::Vec3b>(0, 0), cv::Vec3b(30, 20, 10));
  EXPECT_EQ(bgr.at<cv::Vec3b>(0, 1), cv::Vec3b(0, 100, 200));
  const uint8_t mono[] = {0, 77, 255, 9};
  ConvertIidcToBgr(mono, sizeof mono, 2, 2, IidcColorCoding::kMono8, &bgr);
  EXPECT_EQ(bgr.at<cv::Vec3b>(1, 0), cv::Vec3b(255, 255, 255));
  EXPECT_EQ(bgr.at<cv::Vec3b>(0, 1), cv::Vec3b(77, 77, 77));
}

TEST(IidcFormatTest, Yuv422UyvyMatchesBt601) {
  // Grey (U = V = 128) gives R = G = B = Y; pure-ish colours checked against BT.601 by hand.
  const uint8_t grey[] = {128, 50, 128, 200};
  cv::Mat bgr;
  ConvertIidcToBgr(grey, sizeof grey, 2, 1, IidcColorCoding::kYuv422, &bgr);
  EXPECT_EQ(bgr.at<cv::Vec3b>(0, 0), cv::Vec3b(50, 50, 50));
  EXPECT_EQ(bgr.at<cv::Vec3b>(0, 1), cv::Vec3b(200, 200, 200));
  // Y = 100, U = 90, V = 180: R = 100 + 1.402*52 = 172.9; G = 100 + 0.344*38 - 0.714*52 = 75.9;
  // B = 100 - 1.772*38 = 32.7.
  const uint8_t colour[] = {90, 100, 180, 100};
  ConvertIidcToBgr(colour, sizeof colour, 2, 1, IidcColorCoding::kYuv422, &bgr);
  EXPECT_EQ(bgr.at<cv::Vec3b>(0, 0), cv::Vec3b(33, 76, 173));
  // Round trip against OpenCV's BGR->YCrCb (BT.601 full range) on a colour ramp: within 2 levels.
  cv::Mat ramp(4, 16, CV_8UC3);
  for (int y = 0; y < 4; ++y)
    for (int x = 0; x < 16; ++x) ramp.at<cv::Vec3b>(y, x) = cv::Vec3b(16 * x, 60 * y, 255 - 16 * x);
  cv::Mat yuv;
  cv::cvtColor(ramp, yuv, cv::COLOR_BGR2YCrCb);  // Y Cr(V) Cb(U) per pixel, BT.601 full range
  std::vector<uint8_t> uyvy;
  for (int y = 0; y < 4; ++y)
    for (int x = 0; x < 16; x += 2) {
      const cv::Vec3b a = yuv.at<cv::Vec3b>(y, x), b = yuv.at<cv::Vec3b>(y, x + 1);
      // Pairs of equal colour (x, x+1 differ): compare only even pixels, whose chroma is exact.
      uyvy.insert(uyvy.end(), {a[2], a[0], a[1], b[0]});
    }
  ConvertIidcToBgr(uyvy.data(), uyvy.size(), 16, 4, IidcColorCoding::kYuv422, &bgr);
  double worst = 0;
  for (int y = 0; y < 4; ++y)
    for (int x = 0; x < 16; x += 2)
      for (int c = 0; c < 3; ++c)
        worst = std::max(worst, std::abs(double(bgr.at<cv::Vec3b>(y, x)[c]) - ramp.at<cv::Vec3b>(y, x)[c]));
  EXPECT_LE(worst, 2.0);
}

TEST(IidcFormatTest, Yuv411AndYuv444Layouts) {
  const uint8_t yuv411[] = {128, 10, 20, 128, 30, 40};  // U Y0 Y1 V Y2 Y3
  cv::Mat bgr;
  ConvertIidcToBgr(yuv411, sizeof yuv411, 4, 1, IidcColorCoding::kYuv411, &bgr);
  EXPECT_EQ(bgr.at<cv::Vec3b>(0, 0), cv::Vec3b(10, 10, 10));
  EXPECT_EQ(bgr.at<cv::Vec3b>(0, 3), cv::Vec3b(40, 40, 40));
  const uint8_t yuv444[] = {128, 99, 128};  // U Y V
  ConvertIidcToBgr(yuv444, sizeof yuv444, 1, 1, IidcColorCoding::kYuv444, &bgr);
  EXPECT_EQ(bgr.at<cv::Vec3b>(0, 0), cv::Vec3b(99, 99, 99));
  EXPECT_EQ(IidcFrameBytes(640, 480, IidcColorCoding::kYuv422), 614400u);
  EXPECT_EQ(IidcFrameBytes(640, 480, IidcColorCoding::kYuv411), 460800u);
}

TEST(IidcFormatTest, WrongSizesThrow) {
  const uint8_t data[6] = {};
  cv::Mat bgr;
  EXPECT_THROW(ConvertIidcToBgr(data, 5, 1, 2, IidcColorCoding::kRgb8, &bgr), Error);
  EXPECT_THROW(ConvertIidcToBgr(data, 6, 3, 1, IidcColorCoding::kYuv422, &bgr), Error);  // odd width
  EXPECT_THROW(ConvertIidcToBgr(nullptr, 0, 0, 0, IidcColorCoding::kMono8, &bgr), Error);
  EXPECT_THROW(IidcColorCodingFromName("yuv420"), Error);
  EXPECT_EQ(IidcColorCodingFromName("rgb8"), IidcColorCoding::kRgb8);
}

TEST(IidcFormatTest, ModesRatesAndSpeeds) {
  EXPECT_EQ(IidcVideoMode(640, 480, IidcColorCoding::kYuv422), DC1394_VIDEO_MODE_640x480_YUV422);
  EXPECT_EQ(IidcVideoMode(640, 480, IidcColorCoding::kRgb8), DC1394_VIDEO_MODE_640x480_RGB8);
  EXPECT_FALSE(IidcVideoMode(800, 600, IidcColorCoding::kRgb8).has_value());
  EXPECT_FALSE(IidcVideoMode(640, 480, IidcColorCoding::kYuv444).has_value());
  EXPECT_EQ(IidcFramerate(15), DC1394_FRAMERATE_15);
  EXPECT_EQ(IidcFramerate(30), DC1394_FRAMERATE_30);
  EXPECT_FALSE(IidcFramerate(25).has_value());
  EXPECT_DOUBLE_EQ(IidcFramerateHz(DC1394_FRAMERATE_15), 15.0);
  EXPECT_DOUBLE_EQ(IidcFramerateHz(DC1394_FRAMERATE_1_875), 1.875);
  EXPECT_EQ(IidcIsoSpeed(400), DC1394_ISO_SPEED_400);
  EXPECT_FALSE(IidcIsoSpeed(300).has_value());
}

TEST(IidcFormatTest, FeatureMapping) {
  EXPECT_EQ(ToDc1394(IidcFeature::kShutter), DC1394_FEATURE_SHUTTER);
  EXPECT_EQ(ToDc1394(IidcFeature::kWhiteBalance), DC1394_FEATURE_WHITE_BALANCE);
  EXPECT_EQ(IidcFeatureFromName("gain"), IidcFeature::kGain);
  EXPECT_THROW(IidcFeatureFromName("zoom"), Error);
  // A Fire-i style shutter range 0..511 (raw register units).
  EXPECT_EQ(IidcRawFromFraction(0.0, 0, 511), 0u);
  EXPECT_EQ(IidcRawFromFraction(1.0, 0, 511), 511u);
  EXPECT_EQ(IidcRawFromFraction(0.5, 0, 511), 256u);  // 255.5 rounds up
  EXPECT_EQ(IidcRawFromFraction(2.0, 10, 20), 20u);   // clamped
  EXPECT_EQ(IidcRawFromFraction(0.3, 7, 7), 7u);      // degenerate range
  EXPECT_DOUBLE_EQ(IidcFractionFromRaw(256, 0, 512), 0.5);
  EXPECT_DOUBLE_EQ(IidcFractionFromRaw(5, 7, 7), 0.0);
  for (uint32_t raw = 100; raw <= 900; raw += 37) {
    EXPECT_EQ(IidcRawFromFraction(IidcFractionFromRaw(raw, 100, 900), 100, 900), raw);
  }
  EXPECT_THROW(IidcRawFromFraction(0.5, 9, 3), Error);
  EXPECT_THROW(IidcRawFromFraction(std::nan(""), 0, 3), Error);
  const IidcFeatureSetting wb = ParseIidcFeatureSetting("white_balance=0.4/0.6");
  EXPECT_EQ(wb.feature, IidcFeature::kWhiteBalance);
  EXPECT_DOUBLE_EQ(wb.fraction, 0.4);
  EXPECT_DOUBLE_EQ(wb.fraction2, 0.6);
  EXPECT_DOUBLE_EQ(ParseIidcFeatureSetting("shutter=0.25").fraction, 0.25);
  EXPECT_THROW(ParseIidcFeatureSetting("shutter"), Error);
  EXPECT_THROW(ParseIidcFeatureSetting("gain=1.5"), Error);
  EXPECT_THROW(ParseIidcFeatureSetting("white_balance=0.5"), Error);
}

TEST(Dc1394SourceTest, NoBusOrCamerasGivesAClearMessage) {
  if (!ListIidcCameras().empty()) GTEST_SKIP() << "IIDC cameras are attached to this machine";
  Dc1394StereoSource source;
  const SourceStatus s = source.Open();
  EXPECT_EQ(s.code, SourceStatus::Code::kUnavailable);
  EXPECT_NE(s.message.find("no IIDC cameras found on the Firewire bus"), std::string::npos) << s.message;
  StereoFrame f;
  EXPECT_EQ(source.Start().code, SourceStatus::Code::kNotOpen);
  EXPECT_EQ(source.Read(&f).code, SourceStatus::Code::kNotOpen);
  EXPECT_EQ(source.Info().kind, SourceKind::kDc1394);
}

TEST(Dc1394SourceTest, BadOptionsThrow) {
  Dc1394Options o;
  o.rate_hz = 25;
  EXPECT_THROW(Dc1394StereoSource{o}, Error);
  o = {};
  o.width_px = 800;
  EXPECT_THROW(Dc1394StereoSource{o}, Error);
  o = {};
  o.left_guid = o.right_guid = 0x0814436102aa2f1dull;
  EXPECT_THROW(Dc1394StereoSource{o}, Error);
  o = {};
  o.iso_speed_mbps = 123;
  EXPECT_THROW(Dc1394StereoSource{o}, Error);
}

}  // namespace
}  // namespace facecap
