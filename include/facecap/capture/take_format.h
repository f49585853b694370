// The project's take format: one folder per recording (docs/capture.md).
//
//   take.json        metadata (TakeMetadata), replaced atomically (temp + rename) while recording
//   timestamps.csv   "take_index,source_index,left_time_s,right_time_s", one line per frame,
//                    appended only after both images of that frame are on disk
//   left/000000.png  lossless 8-bit BGR PNG frames, written as .part then renamed
//   right/000000.png
//   truth/000000.json  optional per-frame ground truth (synthetic takes)
//
// A take cut by a crash is read up to the last complete timestamps.csv line whose images exist.
#pragma once

#include <cstdint>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "facecap/capture/stereo_frame.h"
#include "facecap/core/camera.h"

namespace facecap {

inline constexpr int kTakeFormatVersion = 1;

struct TakeMetadata {
  int version = kTakeFormatVersion;
  SourceKind source_kind = SourceKind::kSynthetic;
  std::string source_description;
  int width_px = 0;
  int height_px = 0;
  double rate_hz = 0.0;                             // nominal rate of the source; 0 = unknown
  std::string start_time_utc;                       // ISO 8601, "2024-05-01T12:00:00.123Z"
  int64_t frame_count = 0;                          // frames written so far (may lag the timestamps after a crash)
  int64_t dropped_frames = 0;                       // frames the writer's queue refused
  bool complete = false;                            // true once the writer closed normally
  std::string error;                                // why recording stopped early, empty otherwise
  std::optional<StereoRig> rig;                     // when the cameras were calibrated / synthetic
  nlohmann::json extra = nlohmann::json::object();  // source settings (synthetic seed, ...)
  // "png" (lossless, compressed) or "bmp" (lossless, raw 24-bit BGR: the fastest to write,
  // issue 15); the frames' file extension.
  std::string image_format = "png";
};

nlohmann::json TakeMetadataToJson(const TakeMetadata& metadata);
// Parses take.json. `where` names the file in messages. Throws facecap::Error naming the bad field
// ("take.json: field 'rate_hz' must be a non-negative number").
TakeMetadata TakeMetadataFromJson(const nlohmann::json& j, const std::string& where);

// One line of timestamps.csv.
struct TakeTimestamp {
  int64_t take_index = 0;
  int64_t source_index = 0;
  double left_time_s = 0;
  double right_time_s = 0;
};

// Paths inside a take folder.
std::string TakeMetadataPath(const std::string& take_dir);
std::string TakeTimestampsPath(const std::string& take_dir);
std::string TakeImagePath(const std::string& take_dir, bool left, int64_t take_index,
                          const std::string& image_format = "png");
std::string TakeTruthPath(const std::string& take_dir, int64_t take_index);

// Reads take.json; throws facecap::Error for a missing or malformed file.
TakeMetadata ReadTakeMetadata(const std::string& take_dir);
// Writes take.json atomically; throws facecap::Error on failure (full disk).
void WriteTakeMetadata(const std::string& take_dir, const TakeMetadata& metadata, bool sync = false);

// Reads timestamps.csv up to the last complete, well-formed line (a crash may leave a partial
// last line, which is ignored). Lines must be numbered 0, 1, 2...; a gap or garbage in the middle
// throws facecap::Error naming the line. A missing file is an empty take.
std::vector<TakeTimestamp> ReadTakeTimestamps(const std::string& take_dir);
std::string FormatTakeTimestamp(const TakeTimestamp& t);  // one line with '\n'

// Current wall-clock time as ISO 8601 UTC with milliseconds.
std::string NowIso8601Utc();

}  // namespace facecap
