#include "facecap/core/frame_spool.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <string>

#include "facecap/core/error.h"

namespace facecap {
namespace {

// The folder for temporary files: $TMPDIR, else /tmp.
std::string TempFolder() {
  const char* dir = std::getenv("TMPDIR");
  return dir && *dir ? dir : "/tmp";
}

}  // namespace

FrameSpool::FrameSpool(size_t floats_per_frame) : floats_per_frame_(floats_per_frame) {
  if (floats_per_frame == 0) throw Error("frame spool: a frame must hold at least one value");
  std::string name = TempFolder() + "/facecap-frames-XXXXXX";
  fd_ = mkstemp(name.data());
  if (fd_ < 0)
    throw Error("frame spool: cannot create a temporary file in " + TempFolder() + ": " + std::strerror(errno));
  unlink(name.c_str());  // unnamed from now on: the file goes when it is closed, even after a crash
}

FrameSpool::~FrameSpool() {
  if (fd_ >= 0) close(fd_);
}

int64_t FrameSpool::frame_count() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return frames_;
}

int64_t FrameSpool::Append(const float* values, size_t count) {
  if (count != floats_per_frame_)
    throw Error("frame spool: a frame of " + std::to_string(count) + " values, expected " +
                std::to_string(floats_per_frame_));
  std::lock_guard<std::mutex> lock(mutex_);
  const size_t frame_bytes = floats_per_frame_ * sizeof(float);
  const char* bytes = reinterpret_cast<const char*>(values);
  off_t at = static_cast<off_t>(frames_) * static_cast<off_t>(frame_bytes);
  for (size_t done = 0; done < frame_bytes;) {
    const ssize_t n = pwrite(fd_, bytes + done, frame_bytes - done, at + static_cast<off_t>(done));
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0)
      throw Error("frame spool: cannot write frame " + std::to_string(frames_) + " to the temporary file in " +
                  TempFolder() + " (" + (n < 0 ? std::strerror(errno) : "disk full") + ")");
    done += static_cast<size_t>(n);
  }
  return frames_++;
}

void FrameSpool::Read(int64_t index, float* values) const {
  if (index < 0 || index >= frame_count())
    throw Error("frame spool: frame " + std::to_string(index) + " of " + std::to_string(frame_count()));
  const size_t frame_bytes = floats_per_frame_ * sizeof(float);
  char* bytes = reinterpret_cast<char*>(values);
  const off_t at = static_cast<off_t>(index) * static_cast<off_t>(frame_bytes);
  for (size_t done = 0; done < frame_bytes;) {
    const ssize_t n = pread(fd_, bytes + done, frame_bytes - done, at + static_cast<off_t>(done));
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0)
      throw Error("frame spool: cannot read frame " + std::to_string(index) + " back from its temporary file (" +
                  (n < 0 ? std::strerror(errno) : "file shorter than expected") + ")");
    done += static_cast<size_t>(n);
  }
}

}  // namespace facecap
