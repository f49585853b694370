#include "facecap/capture/take_writer.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>

#include "facecap/core/error.h"
#include "facecap/core/file_io.h"

namespace facecap {
namespace fs = std::filesystem;

void TakeWriterOptions::Check() const {
  if (directory.empty()) throw Error("take writer: output directory is empty");
  if (queue_capacity < 1) throw Error("take writer: queue_capacity must be >= 1");
  if (png_compression < 0 || png_compression > 9) {
    throw Error("take writer: png_compression must be in 0..9");
  }
  if (metadata_every_frames < 1) throw Error("take writer: metadata_every_frames must be >= 1");
  if (image_format != "png" && image_format != "bmp")
    throw Error("take writer: image_format must be \"png\" or \"bmp\", not \"" + image_format + "\"");
}

TakeWriter::TakeWriter(TakeWriterOptions options, TakeMetadata metadata)
    : options_(std::move(options)), metadata_(std::move(metadata)) {
  options_.Check();
}

TakeWriter::~TakeWriter() { Close(); }

void TakeWriter::Open() {
  if (open_) throw Error(options_.directory + ": take writer already open");
  const std::string& dir = options_.directory;
  if (fs::exists(TakeMetadataPath(dir))) {
    throw Error(dir + ": already holds a take (take.json exists); choose another folder");
  }
  if (metadata_.width_px <= 0 || metadata_.height_px <= 0) {
    throw Error(dir + ": take metadata needs the image size (width_px, height_px)");
  }
  std::error_code ec;
  for (const char* sub : {"", "/left", "/right", "/truth"}) {
    fs::create_directories(dir + sub, ec);
    if (ec) throw Error(dir + sub + ": cannot create folder (" + ec.message() + ")");
  }
  metadata_.version = kTakeFormatVersion;
  metadata_.image_format = options_.image_format;
  metadata_.start_time_utc = NowIso8601Utc();
  metadata_.frame_count = 0;
  metadata_.dropped_frames = 0;
  metadata_.complete = false;
  metadata_.error.clear();
  WriteTakeMetadata(dir, metadata_, options_.sync_to_disk);
  const std::string ts_path = TakeTimestampsPath(dir);
  timestamps_fd_ = ::open(ts_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_APPEND | O_CLOEXEC, 0644);
  if (timestamps_fd_ < 0) throw Error(ts_path + ": cannot create (" + std::strerror(errno) + ")");
  const std::string header = "take_index,source_index,left_time_s,right_time_s\n";
  if (::write(timestamps_fd_, header.data(), header.size()) != static_cast<ssize_t>(header.size())) {
    const int err = errno;
    ::close(timestamps_fd_);
    timestamps_fd_ = -1;
    throw Error(ts_path + ": write failed (" + std::strerror(err) + ")");
  }
  stats_ = TakeWriterStats{};
  closing_ = false;
  open_ = true;
  thread_ = std::thread(&TakeWriter::Run, this);
}

bool TakeWriter::Push(const StereoFrame& frame, const nlohmann::json& truth) {
  if (!frame.IsValid()) throw Error(options_.directory + ": pushed frame is empty or not 8-bit BGR");
  if (frame.left.cols != metadata_.width_px || frame.left.rows != metadata_.height_px) {
    throw Error(options_.directory + ": pushed frame is " + std::to_string(frame.left.cols) + "x" +
                std::to_string(frame.left.rows) + ", take is " + std::to_string(metadata_.width_px) + "x" +
                std::to_string(metadata_.height_px));
  }
  std::unique_lock<std::mutex> lock(mutex_);
  ++stats_.frames_pushed;
  if (options_.block_when_full) {
    space_.wait(lock, [&] {
      return !open_ || closing_ || stats_.failed || static_cast<int>(queue_.size()) < options_.queue_capacity;
    });
  }
  if (!open_ || closing_ || stats_.failed || static_cast<int>(queue_.size()) >= options_.queue_capacity) {
    ++stats_.frames_dropped;
    return false;
  }
  queue_.push_back({frame.Clone(), truth});
  stats_.queue_depth = static_cast<int>(queue_.size());
  wake_.notify_one();
  return true;
}

void TakeWriter::Run() {
  for (;;) {
    Item item;
    {
      std::unique_lock<std::mutex> lock(mutex_);
      wake_.wait(lock, [&] { return closing_ || !queue_.empty(); });
      if (queue_.empty()) return;  // closing and drained
      item = std::move(queue_.front());
      queue_.pop_front();
      stats_.queue_depth = static_cast<int>(queue_.size());
      space_.notify_all();
      if (stats_.failed) {
        ++stats_.frames_dropped;
        continue;
      }
    }
    std::string error;
    try {
      WriteItem(item);
    } catch (const Error& e) {
      error = e.what();
    }
    // take.json is rewritten (atomically, so with an fsync that can take a while on a busy disk)
    // outside the lock: Push, on the camera's thread, must never wait for the disk (issue 15).
    TakeMetadata snapshot;
    bool update = false;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (!error.empty()) {
        const bool full = error.find(std::strerror(ENOSPC)) != std::string::npos ||
                          error.find(std::strerror(EDQUOT)) != std::string::npos;
        stats_.failed = true;
        space_.notify_all();
        stats_.error = std::string(full ? "disk full, recording stopped: " : "write failed, recording stopped: ") +
                       error + " (" + std::to_string(stats_.frames_written) + " frames kept)";
        ++stats_.frames_dropped;
        metadata_.error = stats_.error;
        snapshot = SnapshotMetadataLocked();
      } else {
        ++stats_.frames_written;
        update = stats_.frames_written % options_.metadata_every_frames == 0;
        if (update) snapshot = SnapshotMetadataLocked();
      }
    }
    if (!error.empty()) {
      try {
        WriteTakeMetadata(options_.directory, snapshot, options_.sync_to_disk);
      } catch (const Error&) {
        // The disk is full: take.json keeps its last good contents; the timestamps still count.
      }
    } else if (update) {
      try {
        WriteTakeMetadata(options_.directory, snapshot, false);
      } catch (const Error& e) {
        std::lock_guard<std::mutex> lock(mutex_);
        stats_.failed = true;
        space_.notify_all();
        stats_.error = std::string("take.json update failed, recording stopped: ") + e.what();
      }
    }
  }
}

void TakeWriter::WriteItem(const Item& item) {
  const int64_t index = stats_.frames_written;  // only this thread changes it
  const bool bmp = options_.image_format == "bmp";
  const std::vector<int> params =
      bmp ? std::vector<int>{} : std::vector<int>{cv::IMWRITE_PNG_COMPRESSION, options_.png_compression};
  std::vector<uchar> png;
  int64_t bytes = 0;
  for (bool left : {true, false}) {
    if (!cv::imencode(bmp ? ".bmp" : ".png", left ? item.frame.left : item.frame.right, png, params)) {
      throw Error(std::string(bmp ? "BMP" : "PNG") + " encoding failed for frame " + std::to_string(index));
    }
    const std::string path = TakeImagePath(options_.directory, left, index, options_.image_format);
    WriteFileBytes(path + ".part", png.data(), png.size(), options_.sync_to_disk);
    RenameFile(path + ".part", path);
    bytes += static_cast<int64_t>(png.size());
  }
  if (!item.truth.is_null()) {
    const std::string text = item.truth.dump() + "\n";
    const std::string path = TakeTruthPath(options_.directory, index);
    WriteFileBytes(path + ".part", text.data(), text.size(), options_.sync_to_disk);
    RenameFile(path + ".part", path);
    bytes += static_cast<int64_t>(text.size());
  }
  const std::string line =
      FormatTakeTimestamp({index, item.frame.index, item.frame.left_time_s, item.frame.right_time_s});
  const ssize_t n = ::write(timestamps_fd_, line.data(), line.size());
  if (n != static_cast<ssize_t>(line.size())) {
    const int err = n < 0 ? errno : ENOSPC;
    throw Error(TakeTimestampsPath(options_.directory) + ": write failed (" + std::strerror(err) + ")");
  }
  if (options_.sync_to_disk && ::fdatasync(timestamps_fd_) != 0) {
    throw Error(TakeTimestampsPath(options_.directory) + ": fdatasync failed (" + std::strerror(errno) + ")");
  }
  std::lock_guard<std::mutex> lock(mutex_);
  stats_.bytes_written += bytes;
}

TakeMetadata TakeWriter::SnapshotMetadataLocked() {
  metadata_.frame_count = stats_.frames_written;
  metadata_.dropped_frames = stats_.frames_dropped;
  return metadata_;
}

void TakeWriter::WriteMetadataLocked(bool sync) {
  WriteTakeMetadata(options_.directory, SnapshotMetadataLocked(), sync);
}

TakeWriterStats TakeWriter::Close() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (!open_) return stats_;
    closing_ = true;
    wake_.notify_all();
    space_.notify_all();
  }
  if (thread_.joinable()) thread_.join();
  std::lock_guard<std::mutex> lock(mutex_);
  open_ = false;
  if (timestamps_fd_ >= 0) {
    if (options_.sync_to_disk) ::fdatasync(timestamps_fd_);
    ::close(timestamps_fd_);
    timestamps_fd_ = -1;
  }
  metadata_.complete = !stats_.failed;
  try {
    WriteMetadataLocked(true);
  } catch (const Error& e) {
    if (!stats_.failed) {
      stats_.failed = true;
      stats_.error = std::string("take.json final update failed: ") + e.what();
    }
  }
  return stats_;
}

TakeWriterStats TakeWriter::Stats() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return stats_;
}

}  // namespace facecap
