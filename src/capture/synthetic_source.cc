#include "facecap/capture/synthetic_source.h"

#include "facecap/core/error.h"

namespace facecap {

SyntheticSource::SyntheticSource(std::shared_ptr<const SyntheticSubject> subject, int64_t frame_count,
                                 PlaybackOptions options)
    : PlaybackSource(options), subject_(std::move(subject)), frame_count_(frame_count) {
  if (!subject_) throw Error("SyntheticSource: no subject");
  if (frame_count_ < 1) throw Error("SyntheticSource: frame_count must be >= 1");
  last_truth_.frame = -1;
}

SourceStatus SyntheticSource::Open() {
  MarkOpen();
  return SourceStatus::Ok();
}

SourceInfo SyntheticSource::Info() const {
  SourceInfo info;
  info.kind = SourceKind::kSynthetic;
  info.description = "synthetic subject (" + std::to_string(subject_->mesh().VertexCount()) + " vertices, " +
                     std::to_string(subject_->markers().size()) + " markers, seed " +
                     std::to_string(subject_->options().seed) + ")";
  info.width_px = subject_->rig().left.width_px;
  info.height_px = subject_->rig().left.height_px;
  info.rate_hz = subject_->options().rate_hz;
  info.frame_count = frame_count_;
  return info;
}

SourceStatus SyntheticSource::LoadFrame(int64_t index, StereoFrame* frame) {
  try {
    SyntheticFrame rendered = subject_->Render(index);
    *frame = std::move(rendered.frame);
    last_truth_ = std::move(rendered.truth);
  } catch (const Error& e) {
    return SourceStatus::Make(SourceStatus::Code::kInvalidInput, e.what());
  }
  return SourceStatus::Ok();
}

}  // namespace facecap
