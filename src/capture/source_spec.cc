#include "facecap/capture/source_spec.h"

#include <algorithm>
#include <cinttypes>
#include <cstdio>

#include "facecap/capture/dc1394_source.h"
#include "facecap/capture/image_sequence_source.h"
#include "facecap/capture/take_source.h"
#include "facecap/capture/uvc_source.h"
#include "facecap/capture/video_pair_source.h"
#include "facecap/core/error.h"

namespace facecap {

namespace {

std::pair<std::string, std::string> SplitPair(const std::string& body, const std::string& spec) {
  const size_t comma = body.find(',');
  if (comma == std::string::npos || comma == 0 || comma + 1 >= body.size()) {
    throw Error("source '" + spec + "': expected two comma-separated parts after ':'");
  }
  return {body.substr(0, comma), body.substr(comma + 1)};
}

int ParseDevice(const std::string& text, const std::string& spec) {
  char* end = nullptr;
  const long v = std::strtol(text.c_str(), &end, 10);
  if (text.empty() || *end != '\0' || v < 0 || v > 255) {
    throw Error("source '" + spec + "': '" + text + "' is not a V4L2 device number");
  }
  return static_cast<int>(v);
}

uint64_t ParseGuid(const std::string& text, const std::string& spec) {
  char* end = nullptr;
  const unsigned long long v = std::strtoull(text.c_str(), &end, 16);
  if (text.empty() || *end != '\0' || v == 0) throw Error("source '" + spec + "': '" + text + "' is not a hex GUID");
  return v;
}

bool LooksLikeVideo(const std::string& path) {
  std::string ext = path.substr(path.find_last_of('.') == std::string::npos ? path.size() : path.find_last_of('.'));
  std::transform(ext.begin(), ext.end(), ext.begin(), ::tolower);
  for (const char* v : {".avi", ".mkv", ".mp4", ".mov", ".webm", ".mpg", ".mpeg", ".m4v", ".ogv"})
    if (ext == v) return true;
  return false;
}

}  // namespace

std::unique_ptr<StereoSource> MakeSourceFromSpec(const std::string& spec, const SourceSpecOptions& o) {
  const size_t colon = spec.find(':');
  const std::string kind = spec.substr(0, colon);
  const std::string body = colon == std::string::npos ? "" : spec.substr(colon + 1);
  if (kind == "uvc") {
    const auto [l, r] = SplitPair(body, spec);
    UvcOptions u;
    u.left_device = ParseDevice(l, spec);
    u.right_device = ParseDevice(r, spec);
    u.width_px = o.width_px;
    u.height_px = o.height_px;
    u.rate_hz = o.rate_hz;
    return std::make_unique<UvcStereoSource>(u);
  }
  if (kind == "dc1394") {
    Dc1394Options d;
    d.width_px = o.width_px;
    d.height_px = o.height_px;
    d.rate_hz = o.rate_hz;
    if (!body.empty()) {
      const auto [l, r] = SplitPair(body, spec);
      d.left_guid = ParseGuid(l, spec);
      d.right_guid = ParseGuid(r, spec);
    }
    return std::make_unique<Dc1394StereoSource>(d);
  }
  if (kind == "files") {
    const auto [l, r] = SplitPair(body, spec);
    if (LooksLikeVideo(l) && LooksLikeVideo(r)) return std::make_unique<VideoPairSource>(l, r, o.playback);
    return std::make_unique<ImageSequenceSource>(l, r, o.rate_hz, o.playback);
  }
  if (kind == "take") {
    if (body.empty()) throw Error("source '" + spec + "': expected take:DIR");
    return std::make_unique<TakeSource>(body, o.playback);
  }
  throw Error("unknown source '" + spec + "' (expected uvc:L,R, dc1394[:GUIDL,GUIDR], files:L,R or take:DIR)");
}

std::vector<CaptureDeviceEntry> ListCaptureDevices() {
  std::vector<CaptureDeviceEntry> out;
  const std::vector<UvcDevice> uvc = ListUvcDevices();
  // Webcams usually expose a capture node and a metadata node: pair every two distinct names.
  std::vector<UvcDevice> capture_nodes;
  for (const UvcDevice& d : uvc) {
    if (!capture_nodes.empty() && capture_nodes.back().name == d.name && d.index == capture_nodes.back().index + 1)
      continue;
    capture_nodes.push_back(d);
  }
  for (size_t i = 0; i + 1 < capture_nodes.size(); ++i) {
    const UvcDevice &a = capture_nodes[i], &b = capture_nodes[i + 1];
    out.push_back({SourceKind::kUvc, "uvc:" + std::to_string(a.index) + "," + std::to_string(b.index),
                   a.name + " (/dev/video" + std::to_string(a.index) + ") + " + b.name + " (/dev/video" +
                       std::to_string(b.index) + ")"});
  }
  const std::vector<IidcCameraInfo> iidc = ListIidcCameras();
  for (size_t i = 0; i + 1 < iidc.size(); i += 2) {
    char spec[64];
    std::snprintf(spec, sizeof spec, "dc1394:%" PRIx64 ",%" PRIx64, iidc[i].guid, iidc[i + 1].guid);
    out.push_back({SourceKind::kDc1394, spec,
                   iidc[i].vendor + " " + iidc[i].model + " + " + iidc[i + 1].vendor + " " + iidc[i + 1].model});
  }
  return out;
}

}  // namespace facecap
