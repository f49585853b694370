#include "facecap/capture/iidc_format.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>

#include "facecap/core/error.h"

namespace facecap {

const char* IidcColorCodingName(IidcColorCoding c) {
  switch (c) {
    case IidcColorCoding::kMono8: return "mono8";
    case IidcColorCoding::kYuv411: return "yuv411";
    case IidcColorCoding::kYuv422: return "yuv422";
    case IidcColorCoding::kYuv444: return "yuv444";
    case IidcColorCoding::kRgb8: return "rgb8";
  }
  return "unknown";
}

IidcColorCoding IidcColorCodingFromName(const std::string& name) {
  for (IidcColorCoding c : {IidcColorCoding::kMono8, IidcColorCoding::kYuv411, IidcColorCoding::kYuv422,
                            IidcColorCoding::kYuv444, IidcColorCoding::kRgb8}) {
    if (name == IidcColorCodingName(c)) return c;
  }
  throw Error("unknown IIDC colour coding '" + name + "' (expected mono8, yuv411, yuv422, yuv444 or rgb8)");
}

size_t IidcFrameBytes(int w, int h, IidcColorCoding c) {
  const size_t n = static_cast<size_t>(w) * static_cast<size_t>(h);
  switch (c) {
    case IidcColorCoding::kMono8: return n;
    case IidcColorCoding::kYuv411: return n * 3 / 2;
    case IidcColorCoding::kYuv422: return n * 2;
    case IidcColorCoding::kYuv444:
    case IidcColorCoding::kRgb8: return n * 3;
  }
  return 0;
}

namespace {

inline uint8_t Clamp8(double v) { return static_cast<uint8_t>(std::clamp(std::lround(v), 0L, 255L)); }

// BT.601, full-range Y, as libdc1394's YUV2RGB.
inline cv::Vec3b YuvToBgr(int y, int u, int v) {
  const double du = u - 128, dv = v - 128;
  return {Clamp8(y + 1.772 * du), Clamp8(y - 0.344136 * du - 0.714136 * dv), Clamp8(y + 1.402 * dv)};
}

}  // namespace

void ConvertIidcToBgr(const uint8_t* data, size_t bytes, int w, int h, IidcColorCoding coding, cv::Mat* bgr) {
  if (w <= 0 || h <= 0) throw Error("ConvertIidcToBgr: image size must be positive");
  if ((coding == IidcColorCoding::kYuv422 && w % 2) || (coding == IidcColorCoding::kYuv411 && w % 4)) {
    throw Error(std::string("ConvertIidcToBgr: width ") + std::to_string(w) + " is not valid for " +
                IidcColorCodingName(coding));
  }
  const size_t expected = IidcFrameBytes(w, h, coding);
  if (data == nullptr || bytes != expected) {
    throw Error(std::string("ConvertIidcToBgr: a ") + std::to_string(w) + "x" + std::to_string(h) + " " +
                IidcColorCodingName(coding) + " frame has " + std::to_string(expected) + " bytes, got " +
                std::to_string(bytes));
  }
  bgr->create(h, w, CV_8UC3);
  for (int y = 0; y < h; ++y) {
    cv::Vec3b* out = bgr->ptr<cv::Vec3b>(y);
    switch (coding) {
      case IidcColorCoding::kMono8: {
        const uint8_t* p = data + static_cast<size_t>(y) * w;
        for (int x = 0; x < w; ++x) out[x] = {p[x], p[x], p[x]};
        break;
      }
      case IidcColorCoding::kRgb8: {
        const uint8_t* p = data + static_cast<size_t>(y) * w * 3;
        for (int x = 0; x < w; ++x) out[x] = {p[3 * x + 2], p[3 * x + 1], p[3 * x]};
        break;
      }
      case IidcColorCoding::kYuv444: {  // U Y V per pixel
        const uint8_t* p = data + static_cast<size_t>(y) * w * 3;
        for (int x = 0; x < w; ++x) out[x] = YuvToBgr(p[3 * x + 1], p[3 * x], p[3 * x + 2]);
        break;
      }
      case IidcColorCoding::kYuv422: {  // U Y0 V Y1 per pixel pair
        const uint8_t* p = data + static_cast<size_t>(y) * w * 2;
        for (int x = 0; x < w; x += 2, p += 4) {
          out[x] = YuvToBgr(p[1], p[0], p[2]);
          out[x + 1] = YuvToBgr(p[3], p[0], p[2]);
        }
        break;
      }
      case IidcColorCoding::kYuv411: {  // U Y0 Y1 V Y2 Y3 per four pixels
        const uint8_t* p = data + static_cast<size_t>(y) * w * 3 / 2;
        for (int x = 0; x < w; x += 4, p += 6) {
          out[x] = YuvToBgr(p[1], p[0], p[3]);
          out[x + 1] = YuvToBgr(p[2], p[0], p[3]);
          out[x + 2] = YuvToBgr(p[4], p[0], p[3]);
          out[x + 3] = YuvToBgr(p[5], p[0], p[3]);
        }
        break;
      }
    }
  }
}

std::optional<dc1394video_mode_t> IidcVideoMode(int w, int h, IidcColorCoding c) {
  using C = IidcColorCoding;
  if (w == 160 && h == 120 && c == C::kYuv444) return DC1394_VIDEO_MODE_160x120_YUV444;
  if (w == 320 && h == 240 && c == C::kYuv422) return DC1394_VIDEO_MODE_320x240_YUV422;
  if (w == 640 && h == 480) {
    switch (c) {
      case C::kYuv411: return DC1394_VIDEO_MODE_640x480_YUV411;
      case C::kYuv422: return DC1394_VIDEO_MODE_640x480_YUV422;
      case C::kRgb8: return DC1394_VIDEO_MODE_640x480_RGB8;
      case C::kMono8: return DC1394_VIDEO_MODE_640x480_MONO8;
      default: return std::nullopt;
    }
  }
  return std::nullopt;
}

std::optional<dc1394framerate_t> IidcFramerate(double hz) {
  const std::pair<double, dc1394framerate_t> rates[] = {{1.875, DC1394_FRAMERATE_1_875}, {3.75, DC1394_FRAMERATE_3_75},
                                                        {7.5, DC1394_FRAMERATE_7_5},     {15, DC1394_FRAMERATE_15},
                                                        {30, DC1394_FRAMERATE_30},       {60, DC1394_FRAMERATE_60},
                                                        {120, DC1394_FRAMERATE_120},     {240, DC1394_FRAMERATE_240}};
  for (const auto& [r, e] : rates)
    if (std::abs(hz - r) < 1e-6) return e;
  return std::nullopt;
}

double IidcFramerateHz(dc1394framerate_t rate) {
  return 1.875 * std::pow(2.0, static_cast<int>(rate) - static_cast<int>(DC1394_FRAMERATE_1_875));
}

std::optional<dc1394speed_t> IidcIsoSpeed(int megabits) {
  switch (megabits) {
    case 100: return DC1394_ISO_SPEED_100;
    case 200: return DC1394_ISO_SPEED_200;
    case 400: return DC1394_ISO_SPEED_400;
    case 800: return DC1394_ISO_SPEED_800;
    case 1600: return DC1394_ISO_SPEED_1600;
    case 3200: return DC1394_ISO_SPEED_3200;
    default: return std::nullopt;
  }
}

const char* IidcFeatureName(IidcFeature f) {
  switch (f) {
    case IidcFeature::kShutter: return "shutter";
    case IidcFeature::kGain: return "gain";
    case IidcFeature::kWhiteBalance: return "white_balance";
    case IidcFeature::kBrightness: return "brightness";
  }
  return "unknown";
}

IidcFeature IidcFeatureFromName(const std::string& name) {
  for (IidcFeature f :
       {IidcFeature::kShutter, IidcFeature::kGain, IidcFeature::kWhiteBalance, IidcFeature::kBrightness}) {
    if (name == IidcFeatureName(f)) return f;
  }
  throw Error("unknown IIDC feature '" + name + "' (expected shutter, gain, white_balance or brightness)");
}

dc1394feature_t ToDc1394(IidcFeature f) {
  switch (f) {
    case IidcFeature::kShutter: return DC1394_FEATURE_SHUTTER;
    case IidcFeature::kGain: return DC1394_FEATURE_GAIN;
    case IidcFeature::kWhiteBalance: return DC1394_FEATURE_WHITE_BALANCE;
    case IidcFeature::kBrightness: return DC1394_FEATURE_BRIGHTNESS;
  }
  return DC1394_FEATURE_BRIGHTNESS;
}

uint32_t IidcRawFromFraction(double fraction, uint32_t min_raw, uint32_t max_raw) {
  if (min_raw > max_raw) throw Error("IIDC feature range is empty (min > max)");
  if (!std::isfinite(fraction)) throw Error("IIDC feature fraction is not finite");
  const double f = std::clamp(fraction, 0.0, 1.0);
  return min_raw + static_cast<uint32_t>(std::llround(f * static_cast<double>(max_raw - min_raw)));
}

double IidcFractionFromRaw(uint32_t raw, uint32_t min_raw, uint32_t max_raw) {
  if (min_raw > max_raw) throw Error("IIDC feature range is empty (min > max)");
  if (max_raw == min_raw) return 0.0;
  const uint32_t r = std::clamp(raw, min_raw, max_raw);
  return static_cast<double>(r - min_raw) / static_cast<double>(max_raw - min_raw);
}

IidcFeatureSetting ParseIidcFeatureSetting(const std::string& text) {
  const size_t eq = text.find('=');
  if (eq == std::string::npos) throw Error("IIDC feature '" + text + "': expected name=value");
  IidcFeatureSetting s;
  s.feature = IidcFeatureFromName(text.substr(0, eq));
  const std::string value = text.substr(eq + 1);
  auto parse = [&](const std::string& v) {
    char* end = nullptr;
    const double d = std::strtod(v.c_str(), &end);
    if (v.empty() || *end != '\0' || !(d >= 0 && d <= 1)) {
      throw Error("IIDC feature '" + text + "': value '" + v + "' must be a number in 0..1");
    }
    return d;
  };
  if (s.feature == IidcFeature::kWhiteBalance) {
    const size_t slash = value.find('/');
    if (slash == std::string::npos) throw Error("IIDC feature '" + text + "': white_balance needs U/B and V/R as a/b");
    s.fraction = parse(value.substr(0, slash));
    s.fraction2 = parse(value.substr(slash + 1));
  } else {
    s.fraction = parse(value);
  }
  return s;
}

}  // namespace facecap
