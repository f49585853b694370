// The pure half of the IIDC (Firewire, libdc1394) source, testable without cameras: the format-0
// video modes and frame rates of 640x480 IIDC cameras such as the paper's Unibrain Fire-i
// (section 3.1), conversion of their pixel formats to BGR, and the mapping of camera features
// (shutter, gain, white balance, brightness) between libdc1394 and normalised settings.
#pragma once

#include <dc1394/dc1394.h>

#include <cstddef>
#include <cstdint>
#include <opencv2/core.hpp>
#include <optional>
#include <string>

namespace facecap {

enum class IidcColorCoding { kMono8, kYuv411, kYuv422, kYuv444, kRgb8 };
const char* IidcColorCodingName(IidcColorCoding coding);  // "mono8", "yuv411", ...
// Inverse; throws facecap::Error naming the unknown coding.
IidcColorCoding IidcColorCodingFromName(const std::string& name);

// Bytes of one frame in this coding (YUV422: 2 per pixel, UYVY; YUV411: 1.5, UYYVYY; ...).
size_t IidcFrameBytes(int width_px, int height_px, IidcColorCoding coding);

// Converts a raw IIDC frame to 8-bit BGR (`bgr` is (re)allocated). YUV uses the IIDC byte order
// (U Y V Y for 4:2:2) and ITU-R BT.601 with full-range Y, as libdc1394's own converter.
// Throws facecap::Error when `bytes` does not match the size and coding.
void ConvertIidcToBgr(const uint8_t* data, size_t bytes, int width_px, int height_px, IidcColorCoding coding,
                      cv::Mat* bgr);

// Format-0 video mode for a size and coding; nullopt when IIDC format 0 has no such mode.
std::optional<dc1394video_mode_t> IidcVideoMode(int width_px, int height_px, IidcColorCoding coding);
// Frame-rate enum for 1.875 .. 240 fps; nullopt for any other rate.
std::optional<dc1394framerate_t> IidcFramerate(double rate_hz);
double IidcFramerateHz(dc1394framerate_t rate);
// ISO speed enum for 100 .. 3200 Mb/s; nullopt otherwise.
std::optional<dc1394speed_t> IidcIsoSpeed(int megabits);

enum class IidcFeature { kShutter, kGain, kWhiteBalance, kBrightness };
const char* IidcFeatureName(IidcFeature feature);
IidcFeature IidcFeatureFromName(const std::string& name);  // throws facecap::Error
dc1394feature_t ToDc1394(IidcFeature feature);

// Normalised setting (0 = the camera's minimum, 1 = its maximum) -> raw register value, rounded
// and clamped to [min_raw, max_raw]; and back. Throws facecap::Error when min_raw > max_raw or
// the fraction is not finite.
uint32_t IidcRawFromFraction(double fraction, uint32_t min_raw, uint32_t max_raw);
double IidcFractionFromRaw(uint32_t raw, uint32_t min_raw, uint32_t max_raw);

// One feature setting: a fraction of the range, locked in manual mode (auto off). White balance
// takes two fractions (U/B, V/R).
struct IidcFeatureSetting {
  IidcFeature feature = IidcFeature::kShutter;
  double fraction = 0.5;
  double fraction2 = 0.5;  // V/R for white balance
};
// Parses "shutter=0.4", "gain=0.2", "white_balance=0.5/0.6", "brightness=0.5"; throws
// facecap::Error naming the bad part.
IidcFeatureSetting ParseIidcFeatureSetting(const std::string& text);

}  // namespace facecap
