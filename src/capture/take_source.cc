#include "facecap/capture/take_source.h"

#include <filesystem>
#include <opencv2/imgcodecs.hpp>

#include "facecap/core/error.h"
#include "facecap/core/file_io.h"
#include "facecap/core/json_file.h"

namespace facecap {

using Code = SourceStatus::Code;

TakeSource::TakeSource(std::string take_dir, PlaybackOptions options)
    : PlaybackSource(options), dir_(std::move(take_dir)) {}

SourceStatus TakeSource::Open() {
  try {
    metadata_ = ReadTakeMetadata(dir_);
    timestamps_ = ReadTakeTimestamps(dir_);
  } catch (const Error& e) {
    return SourceStatus::Make(Code::kInvalidInput, e.what());
  }
  // A crash between renaming the images and appending the line cannot leave a line without
  // images, but a folder copied half-way can: keep the longest prefix with both images.
  size_t usable = 0;
  while (usable < timestamps_.size() &&
         std::filesystem::exists(TakeImagePath(dir_, true, static_cast<int64_t>(usable), metadata_.image_format)) &&
         std::filesystem::exists(TakeImagePath(dir_, false, static_cast<int64_t>(usable), metadata_.image_format))) {
    ++usable;
  }
  timestamps_.resize(usable);
  MarkOpen();
  return SourceStatus::Ok();
}

SourceInfo TakeSource::Info() const {
  SourceInfo info;
  info.kind = SourceKind::kTake;
  info.description = "take " + dir_ + " (recorded from " + SourceKindName(metadata_.source_kind) +
                     (metadata_.source_description.empty() ? "" : ": " + metadata_.source_description) + ")";
  info.width_px = metadata_.width_px;
  info.height_px = metadata_.height_px;
  info.rate_hz = metadata_.rate_hz;
  info.frame_count = FrameCount();
  return info;
}

SourceStatus TakeSource::LoadFrame(int64_t index, StereoFrame* frame) {
  for (bool left : {true, false}) {
    const std::string path = TakeImagePath(dir_, left, index, metadata_.image_format);
    cv::Mat image = cv::imread(path, cv::IMREAD_COLOR);
    if (image.empty()) return SourceStatus::Make(Code::kIoError, path + ": cannot read the image");
    if (image.cols != metadata_.width_px || image.rows != metadata_.height_px) {
      return SourceStatus::Make(Code::kInvalidInput, path + ": image is " + std::to_string(image.cols) + "x" +
                                                         std::to_string(image.rows) + " but take.json says " +
                                                         std::to_string(metadata_.width_px) + "x" +
                                                         std::to_string(metadata_.height_px));
    }
    (left ? frame->left : frame->right) = image;
  }
  frame->index = index;
  frame->left_time_s = timestamps_[index].left_time_s;
  frame->right_time_s = timestamps_[index].right_time_s;
  return SourceStatus::Ok();
}

std::optional<nlohmann::json> TakeSource::Truth(int64_t index) const {
  const std::string path = TakeTruthPath(dir_, index);
  if (index < 0 || index >= FrameCount() || !std::filesystem::exists(path)) return std::nullopt;
  return ReadJsonFile(path, "frame truth");
}

}  // namespace facecap
