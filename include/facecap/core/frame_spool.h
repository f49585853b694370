// Frames of a fixed number of floats kept in an unnamed temporary file instead of memory: a long
// take's per-frame meshes (the simulated skin of the default face is 213 kB a frame, 3.8 GB for a
// 10-minute take) stay on disk and are read back one at a time (issue 15: bounded memory).
#pragma once

#include <cstddef>
#include <cstdint>
#include <mutex>

namespace facecap {

class FrameSpool {
 public:
  // Throws facecap::Error for zero floats per frame or when no temporary file can be made.
  explicit FrameSpool(size_t floats_per_frame);
  ~FrameSpool();  // the file goes with it
  FrameSpool(const FrameSpool&) = delete;
  FrameSpool& operator=(const FrameSpool&) = delete;

  // Appends one frame of floats_per_frame() values and returns its index. Throws facecap::Error
  // for a wrong count or a failed write (a full disk); the frames before it stay readable.
  int64_t Append(const float* values, size_t count);
  // Reads frame `index` into `values` (floats_per_frame() of them). Throws facecap::Error for an
  // index out of range or a failed read. Safe to call from several threads.
  void Read(int64_t index, float* values) const;

  size_t floats_per_frame() const { return floats_per_frame_; }
  int64_t frame_count() const;
  size_t bytes() const { return static_cast<size_t>(frame_count()) * floats_per_frame_ * sizeof(float); }

 private:
  size_t floats_per_frame_;
  int fd_ = -1;
  int64_t frames_ = 0;
  mutable std::mutex mutex_;  // guards frames_ and appends
};

}  // namespace facecap
