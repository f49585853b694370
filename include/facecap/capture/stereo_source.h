// The one interface every stereo source implements: live cameras (UVC, IIDC), recorded takes,
// video files, image sequences and the synthetic subject. Failures are statuses, never crashes.
#pragma once

#include <cstdint>
#include <string>

#include "facecap/capture/stereo_frame.h"

namespace facecap {

// Result of a source operation. kOk carries no message; anything else says what happened.
struct SourceStatus {
  enum class Code {
    kOk,
    kEndOfStream,   // a finite source has no more frames (not an error)
    kTimeout,       // no frame arrived in time; the caller may retry
    kCameraGone,    // a live camera was unplugged or stopped answering
    kNotOpen,       // Read/Start before Open, or after Close
    kInvalidInput,  // malformed files, bad settings
    kIoError,       // read/write failures
    kUnavailable,   // no device / backend missing ("no IIDC cameras found on the Firewire bus")
  };
  Code code = Code::kOk;
  std::string message;

  bool ok() const { return code == Code::kOk; }
  static SourceStatus Ok() { return {}; }
  static SourceStatus Make(Code code, std::string message) { return {code, std::move(message)}; }
};

const char* StatusCodeName(SourceStatus::Code code);

// Counters a source keeps while streaming (what the Capture panel shows).
struct SourceCounters {
  int64_t frames_delivered = 0;
  int64_t frames_dropped = 0;  // unpaired or lost frames, summed over both cameras
  double last_skew_s = 0.0;    // right - left timestamp of the last delivered pair
};

// A stereo source. Life cycle: Open -> Start -> Read* -> Stop (-> Start ...) -> destructor.
// Read blocks until a frame is available (live sources wait at most `timeout_s`), then fills
// `frame`. Implementations are not thread-safe: one thread drives a source (see CaptureSession).
class StereoSource {
 public:
  virtual ~StereoSource() = default;

  // Acquires the devices/files and validates settings; Info() is valid afterwards.
  virtual SourceStatus Open() = 0;
  // Starts streaming (live cameras begin to grab; file sources rewind to their current position).
  virtual SourceStatus Start() = 0;
  // Stops streaming; a stopped source may be started again.
  virtual SourceStatus Stop() = 0;
  // The next frame; kEndOfStream at the end of a finite, non-looping source.
  virtual SourceStatus Read(StereoFrame* frame, double timeout_s = 1.0) = 0;

  virtual SourceInfo Info() const = 0;
  virtual SourceCounters Counters() const { return counters_; }

  // Seeking, for finite sources; live sources return false.
  virtual bool CanSeek() const { return false; }
  // Moves so the next Read returns frame `index`; kInvalidInput when out of range.
  virtual SourceStatus Seek(int64_t /*index*/) {
    return SourceStatus::Make(SourceStatus::Code::kInvalidInput, "this source cannot seek");
  }

 protected:
  SourceCounters counters_;
};

}  // namespace facecap
