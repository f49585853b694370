// Two IIDC (Firewire) cameras through libdc1394 as one stereo source: the paper's rig of two
// Unibrain Fire-i at 640x480 synchronised over the 1394 bus (section 3.1). Cameras are picked by
// GUID, set to a format-0 mode (RGB8 or YUV422 -> BGR), frame rate and ISO speed, captured into
// DMA ring buffers and started back to back; features are set and locked in manual mode.
// Frames carry libdc1394's timestamps and are paired like the UVC source (half a period).
#pragma once

#include <atomic>
#include <cstdint>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "facecap/capture/iidc_format.h"
#include "facecap/capture/live_pair_queue.h"
#include "facecap/capture/stereo_source.h"

namespace facecap {

struct Dc1394Options {
  uint64_t left_guid = 0;   // 0 = the first camera on the bus
  uint64_t right_guid = 0;  // 0 = the second camera on the bus
  int width_px = 640, height_px = 480;
  IidcColorCoding coding = IidcColorCoding::kYuv422;
  double rate_hz = 30;  // 15 or 30 for the Fire-i
  int iso_speed_mbps = 400;
  int dma_buffers = 4;                       // ring buffer depth per camera
  std::vector<IidcFeatureSetting> features;  // set in manual mode (locked), in order
  double timeout_s = 2.0;                    // no frame for this long = camera gone
  void Check() const;                        // throws facecap::Error naming the bad option
};

struct IidcCameraInfo {
  uint64_t guid = 0;
  std::string vendor, model;
};
// Cameras on the bus; empty when there is no bus, no driver or no camera (never throws).
std::vector<IidcCameraInfo> ListIidcCameras();

class Dc1394StereoSource : public StereoSource {
 public:
  explicit Dc1394StereoSource(Dc1394Options options = {});
  ~Dc1394StereoSource() override;

  // kUnavailable "no IIDC cameras found on the Firewire bus" without bus or cameras; kUnavailable
  // naming the GUID when a requested camera is absent; kInvalidInput for a mode the camera refuses.
  SourceStatus Open() override;
  SourceStatus Start() override;
  SourceStatus Stop() override;
  SourceStatus Read(StereoFrame* frame, double timeout_s = 1.0) override;
  SourceInfo Info() const override;
  SourceCounters Counters() const override;

  // Feature settings the cameras refused (a camera without absolute shutter, etc.).
  const std::vector<std::string>& refused() const { return refused_; }

 private:
  struct Handles;
  void Grab(int side);
  void Close();

  Dc1394Options options_;
  std::unique_ptr<Handles> handles_;
  std::vector<std::string> refused_;
  std::string description_;
  std::atomic<bool> running_{false};
  std::thread grabbers_[2];
  LivePairQueue pairs_;
};

}  // namespace facecap
