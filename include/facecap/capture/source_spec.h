// Choosing a source by a short text spec (the CLI's --source, the studio's source list):
//   uvc:L,R                 two V4L2 devices by number            (UvcStereoSource)
//   dc1394[:GUIDL,GUIDR]    two IIDC cameras, hex GUIDs optional  (Dc1394StereoSource)
//   files:L,R               two videos, or two image patterns ("%04d" or "*")
//   take:DIR                a recorded take                        (TakeSource)
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "facecap/capture/playback_source.h"
#include "facecap/capture/stereo_source.h"

namespace facecap {

struct SourceSpecOptions {
  int width_px = 640, height_px = 480;
  double rate_hz = 30;       // live cameras; image sequences use it as their rate
  PlaybackOptions playback;  // file sources
};

// Builds the source (not opened). Throws facecap::Error naming the malformed part of the spec.
std::unique_ptr<StereoSource> MakeSourceFromSpec(const std::string& spec, const SourceSpecOptions& options = {});

// What the studio's Capture panel lists: each entry's spec can be given to MakeSourceFromSpec.
struct CaptureDeviceEntry {
  SourceKind kind = SourceKind::kUvc;
  std::string spec;   // "uvc:0,1", "dc1394:GUID,GUID"
  std::string label;  // "HD Webcam C270 (/dev/video0) + ... (/dev/video2)"
};
// Live stereo pairs available now: consecutive UVC devices and the IIDC cameras on the bus.
// Never throws; empty when nothing is attached.
std::vector<CaptureDeviceEntry> ListCaptureDevices();

}  // namespace facecap
