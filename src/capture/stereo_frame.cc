#include "facecap/capture/stereo_frame.h"

#include "facecap/capture/stereo_source.h"
#include "facecap/core/error.h"

namespace facecap {

bool StereoFrame::IsValid() const {
  return !left.empty() && !right.empty() && left.type() == CV_8UC3 && right.type() == CV_8UC3 &&
         left.size() == right.size();
}

StereoFrame StereoFrame::Clone() const {
  StereoFrame copy = *this;
  copy.left = left.clone();
  copy.right = right.clone();
  return copy;
}

const char* SourceKindName(SourceKind kind) {
  switch (kind) {
    case SourceKind::kSynthetic: return "synthetic";
    case SourceKind::kTake: return "take";
    case SourceKind::kVideoFiles: return "video";
    case SourceKind::kImageSequence: return "images";
    case SourceKind::kUvc: return "uvc";
    case SourceKind::kDc1394: return "dc1394";
  }
  return "unknown";
}

SourceKind SourceKindFromName(const std::string& name) {
  for (SourceKind kind : {SourceKind::kSynthetic, SourceKind::kTake, SourceKind::kVideoFiles,
                          SourceKind::kImageSequence, SourceKind::kUvc, SourceKind::kDc1394}) {
    if (name == SourceKindName(kind)) return kind;
  }
  throw Error("unknown source kind '" + name + "' (expected synthetic, take, video, images, uvc or dc1394)");
}

const char* StatusCodeName(SourceStatus::Code code) {
  using C = SourceStatus::Code;
  switch (code) {
    case C::kOk: return "ok";
    case C::kEndOfStream: return "end of stream";
    case C::kTimeout: return "timeout";
    case C::kCameraGone: return "camera gone";
    case C::kNotOpen: return "not open";
    case C::kInvalidInput: return "invalid input";
    case C::kIoError: return "i/o error";
    case C::kUnavailable: return "unavailable";
  }
  return "unknown";
}

}  // namespace facecap
