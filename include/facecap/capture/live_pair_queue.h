// The hand-over between two live cameras' grabber threads and the one thread that reads stereo
// pairs (UVC webcams, IIDC cameras): a FramePairer under a lock, a wait with a timeout, and the
// "camera gone" state, so a source's Read says at once why no frame comes.
#pragma once

#include <condition_variable>
#include <mutex>
#include <string>

#include <opencv2/core.hpp>

#include "facecap/capture/frame_pairing.h"
#include "facecap/capture/stereo_source.h"

namespace facecap {

class LivePairQueue {
 public:
  // Starts afresh (pending frames, counters and a gone state are cleared). Pairs are formed from
  // frames at most max_skew_s apart (half a frame period); at most max_pending frames (per side)
  // and pairs wait (FramePairer). Throws facecap::Error if max_skew_s <= 0 or max_pending < 1.
  void Reset(double max_skew_s, size_t max_pending = 8);
  // Called by camera `side`'s grabber thread (0 = left, 1 = right) with its capture timestamp.
  void Push(int side, double time_s, cv::Mat image);
  // A camera stopped; every later Read returns kCameraGone with this message (the first one kept).
  void MarkGone(const std::string& message);
  // The stream has ended (a source of a fixed number of frames): pending frames are paired, and
  // once those pairs are read every later Read returns kEndOfStream with `message`.
  void MarkEnded(const std::string& message);
  // Waits at most timeout_s for the next pair. kOk with *frame filled; kCameraGone once a camera
  // is gone (pairs completed before that are still delivered first); kTimeout naming `source`.
  SourceStatus Read(StereoFrame* frame, double timeout_s, const std::string& source);
  SourceCounters Counters() const;

 private:
  mutable std::mutex mutex_;
  std::condition_variable ready_;
  FramePairer pairer_{1.0};
  std::string gone_message_;
  std::string ended_message_;
  SourceCounters counters_;
};

}  // namespace facecap
