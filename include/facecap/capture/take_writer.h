// Records stereo frames to a take folder (take_format.h) on a background thread. Push never
// blocks the capture thread: frames wait in a bounded queue and a full queue drops (and counts)
// the frame. Crash-safe: images are written as .part files and renamed, then the frame's
// timestamps line is appended, and take.json is replaced atomically every few frames, so a
// writer killed at any moment leaves a take that reopens with every frame whose line was written.
// A write failure (full disk) stops the recording with a message; frames already written stay.
#pragma once

#include <condition_variable>
#include <cstdint>
#include <deque>
#include <mutex>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>

#include "facecap/capture/stereo_frame.h"
#include "facecap/capture/take_format.h"

namespace facecap {

struct TakeWriterOptions {
  std::string directory;    // created if missing; must not already hold a take
  int queue_capacity = 16;  // frames waiting to be written; >= 1
  // zlib level 0..9, lossless at every level. 0 (stored, no deflate search) takes about half the
  // CPU of level 1 per frame at ~1.7x its disk (issue 15; docs/benchmarks.md).
  int png_compression = 0;
  bool sync_to_disk = false;       // fsync each file: survives power loss, not only a crash
  int metadata_every_frames = 15;  // how often take.json's frame_count is refreshed; >= 1
  bool block_when_full = false;    // offline sources (synthetic, files): Push waits instead of dropping
  // "png" or "bmp": raw 24-bit BGR frames, lossless with no encoding cost (several times faster than
  // PNG level 0, ~1.7x its disk); live recording (`record` from cameras) uses "bmp".
  std::string image_format = "png";
  // Throws facecap::Error naming the bad option.
  void Check() const;
};

struct TakeWriterStats {
  int64_t frames_pushed = 0;   // Push calls
  int64_t frames_written = 0;  // frames whose timestamps line is on disk
  int64_t frames_dropped = 0;  // refused because the queue was full or the writer had failed
  int64_t bytes_written = 0;   // image + truth bytes
  int queue_depth = 0;
  bool failed = false;  // a write failed; recording stopped
  std::string error;    // the failure ("disk full: ...")
};

class TakeWriter {
 public:
  // `metadata` describes the source (kind, size, rate, rig, extra); counts and times are filled in.
  TakeWriter(TakeWriterOptions options, TakeMetadata metadata);
  ~TakeWriter();  // Close()s
  TakeWriter(const TakeWriter&) = delete;
  TakeWriter& operator=(const TakeWriter&) = delete;

  // Creates the folder, left/, right/, truth/, take.json and timestamps.csv, starts the thread.
  // Throws facecap::Error when the folder already holds a take or cannot be created.
  void Open();
  // Queues a deep copy of `frame` (and its truth JSON, written to truth/NNNNNN.json unless null).
  // Returns false when the frame was dropped (queue full, writer failed or not open); with
  // block_when_full it waits for space instead (live capture must never set that).
  // The frame must be valid and match the metadata's size; otherwise throws facecap::Error.
  bool Push(const StereoFrame& frame, const nlohmann::json& truth = nullptr);
  // Writes everything queued, marks take.json complete, stops the thread. Idempotent.
  TakeWriterStats Close();

  TakeWriterStats Stats() const;
  const std::string& directory() const { return options_.directory; }

 private:
  struct Item {
    StereoFrame frame;
    nlohmann::json truth;
  };
  void Run();
  void WriteItem(const Item& item);
  TakeMetadata SnapshotMetadataLocked();  // the metadata with the current counts (mutex_ held)
  void WriteMetadataLocked(bool sync);

  TakeWriterOptions options_;
  TakeMetadata metadata_;
  mutable std::mutex mutex_;
  std::condition_variable wake_;
  std::condition_variable space_;
  std::deque<Item> queue_;
  TakeWriterStats stats_;
  bool open_ = false;
  bool closing_ = false;
  int timestamps_fd_ = -1;
  std::thread thread_;
};

}  // namespace facecap
