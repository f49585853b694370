// Two UVC webcams through OpenCV's V4L2 backend as one stereo source. Each camera is grabbed on
// its own thread; frames are paired by capture timestamp (FramePairer, half a frame period),
// unpaired frames are dropped and counted. Automatic exposure, focus and white balance are
// switched off where the driver allows; what it refused is reported (refused()).
#pragma once

#include <atomic>
#include <memory>
#include <opencv2/videoio.hpp>
#include <string>
#include <thread>
#include <vector>

#include "facecap/capture/live_pair_queue.h"
#include "facecap/capture/stereo_source.h"

namespace facecap {

struct UvcOptions {
  int left_device = 0;  // /dev/videoN
  int right_device = 1;
  int width_px = 640, height_px = 480;
  double rate_hz = 30;
  std::string fourcc = "MJPG";  // requested pixel format ("" = driver default)
  bool manual_exposure = true;  // auto exposure off
  double exposure = -1;         // driver units; < 0 keeps the current value
  bool autofocus_off = true;
  bool auto_white_balance_off = true;
  double gone_after_s = 2.0;  // no frame from a camera for this long = camera gone
  void Check() const;         // throws facecap::Error naming the bad option
};

// A V4L2 video node found on this machine.
struct UvcDevice {
  int index = 0;     // N of /dev/videoN
  std::string name;  // from /sys/class/video4linux/videoN/name
};
// Lists /dev/video* nodes (metadata nodes included: opening one simply fails). Empty when none.
std::vector<UvcDevice> ListUvcDevices();

class UvcStereoSource : public StereoSource {
 public:
  explicit UvcStereoSource(UvcOptions options = {});
  ~UvcStereoSource() override;

  // kUnavailable when a device cannot be opened; kInvalidInput when the two deliver different
  // sizes. Settings the driver refused are listed in refused(), not an error.
  SourceStatus Open() override;
  SourceStatus Start() override;
  SourceStatus Stop() override;
  // Waits for the next pair; kTimeout after timeout_s, kCameraGone when a camera stopped.
  SourceStatus Read(StereoFrame* frame, double timeout_s = 1.0) override;
  SourceInfo Info() const override;
  SourceCounters Counters() const override;

  const std::vector<std::string>& refused() const { return refused_; }

 private:
  void Grab(int side);

  UvcOptions options_;
  cv::VideoCapture cams_[2];
  std::vector<std::string> refused_;
  int width_px_ = 0, height_px_ = 0;
  double rate_hz_ = 0;
  bool open_ = false;
  std::atomic<bool> running_{false};
  std::thread grabbers_[2];
  LivePairQueue pairs_;
};

}  // namespace facecap
