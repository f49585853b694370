#include "facecap/capture/dc1394_source.h"

#include <algorithm>
#include <chrono>
#include <cinttypes>
#include <cstdio>

#include "facecap/core/error.h"

namespace facecap {

using Code = SourceStatus::Code;

namespace {
constexpr const char* kNoCameras = "no IIDC cameras found on the Firewire bus";

std::string GuidText(uint64_t guid) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%016" PRIx64, guid);
  return buf;
}
}  // namespace

void Dc1394Options::Check() const {
  if (!IidcVideoMode(width_px, height_px, coding)) {
    throw Error("dc1394: no IIDC format-0 mode " + std::to_string(width_px) + "x" + std::to_string(height_px) + " " +
                IidcColorCodingName(coding));
  }
  if (!IidcFramerate(rate_hz)) throw Error("dc1394: rate " + std::to_string(rate_hz) + " Hz is not an IIDC rate");
  if (!IidcIsoSpeed(iso_speed_mbps)) throw Error("dc1394: ISO speed must be 100, 200, 400, 800, 1600 or 3200");
  if (dma_buffers < 2 || dma_buffers > 64) throw Error("dc1394: dma_buffers must be 2..64");
  if (left_guid != 0 && left_guid == right_guid) throw Error("dc1394: left and right GUIDs are the same");
  if (!(timeout_s > 0)) throw Error("dc1394: timeout_s must be > 0");
}

struct Dc1394StereoSource::Handles {
  dc1394_t* bus = nullptr;
  dc1394camera_t* cams[2] = {nullptr, nullptr};
  bool capturing[2] = {false, false};
  ~Handles() {
    for (int s = 0; s < 2; ++s) {
      if (cams[s]) {
        dc1394_video_set_transmission(cams[s], DC1394_OFF);
        if (capturing[s]) dc1394_capture_stop(cams[s]);
        dc1394_camera_free(cams[s]);
      }
    }
    if (bus) dc1394_free(bus);
  }
};

std::vector<IidcCameraInfo> ListIidcCameras() {
  std::vector<IidcCameraInfo> out;
  dc1394_t* bus = dc1394_new();
  if (!bus) return out;
  dc1394camera_list_t* list = nullptr;
  if (dc1394_camera_enumerate(bus, &list) == DC1394_SUCCESS && list) {
    for (uint32_t i = 0; i < list->num; ++i) {
      IidcCameraInfo info;
      info.guid = list->ids[i].guid;
      if (dc1394camera_t* cam = dc1394_camera_new(bus, info.guid)) {
        info.vendor = cam->vendor ? cam->vendor : "";
        info.model = cam->model ? cam->model : "";
        dc1394_camera_free(cam);
      }
      out.push_back(info);
    }
    dc1394_camera_free_list(list);
  }
  dc1394_free(bus);
  return out;
}

Dc1394StereoSource::Dc1394StereoSource(Dc1394Options options) : options_(std::move(options)) { options_.Check(); }

Dc1394StereoSource::~Dc1394StereoSource() { Close(); }

void Dc1394StereoSource::Close() {
  Dc1394StereoSource::Stop();  // this class's own: Close runs in the destructor too
  handles_.reset();
}

SourceStatus Dc1394StereoSource::Open() {
  Close();
  refused_.clear();
  auto handles = std::make_unique<Handles>();
  handles->bus = dc1394_new();
  if (!handles->bus)
    return SourceStatus::Make(Code::kUnavailable, std::string(kNoCameras) + " (libdc1394 found no Firewire driver)");
  dc1394camera_list_t* list = nullptr;
  if (dc1394_camera_enumerate(handles->bus, &list) != DC1394_SUCCESS || !list) {
    return SourceStatus::Make(Code::kUnavailable, std::string(kNoCameras) + " (no bus could be enumerated)");
  }
  std::vector<uint64_t> guids;
  for (uint32_t i = 0; i < list->num; ++i) guids.push_back(list->ids[i].guid);
  dc1394_camera_free_list(list);
  if (guids.empty()) return SourceStatus::Make(Code::kUnavailable, kNoCameras);
  uint64_t wanted[2] = {options_.left_guid, options_.right_guid};
  for (int s = 0; s < 2; ++s) {
    if (wanted[s] != 0) {
      if (std::find(guids.begin(), guids.end(), wanted[s]) == guids.end()) {
        return SourceStatus::Make(Code::kUnavailable, std::string(s == 0 ? "left" : "right") + " IIDC camera " +
                                                          GuidText(wanted[s]) + " is not on the Firewire bus");
      }
    } else {
      for (uint64_t g : guids)
        if (g != wanted[0] && g != wanted[1]) {
          wanted[s] = g;
          break;
        }
      if (wanted[s] == 0) {
        return SourceStatus::Make(Code::kUnavailable, "only " + std::to_string(guids.size()) +
                                                          " IIDC camera on the Firewire bus; a stereo rig needs 2");
      }
    }
  }
  const dc1394video_mode_t mode = *IidcVideoMode(options_.width_px, options_.height_px, options_.coding);
  const dc1394framerate_t rate = *IidcFramerate(options_.rate_hz);
  const dc1394speed_t speed = *IidcIsoSpeed(options_.iso_speed_mbps);
  description_ = "dc1394";
  for (int s = 0; s < 2; ++s) {
    const std::string side = s == 0 ? "left" : "right";
    dc1394camera_t* cam = dc1394_camera_new(handles->bus, wanted[s]);
    if (!cam)
      return SourceStatus::Make(Code::kUnavailable, side + " IIDC camera " + GuidText(wanted[s]) + " cannot be opened");
    handles->cams[s] = cam;
    description_ += " " + side + "=" + GuidText(wanted[s]) + " (" + (cam->vendor ? cam->vendor : "") + " " +
                    (cam->model ? cam->model : "") + ")";
    if (options_.iso_speed_mbps > 400) dc1394_video_set_operation_mode(cam, DC1394_OPERATION_MODE_1394B);
    if (dc1394_video_set_iso_speed(cam, speed) != DC1394_SUCCESS) {
      return SourceStatus::Make(Code::kInvalidInput,
                                side + " camera refused ISO speed " + std::to_string(options_.iso_speed_mbps));
    }
    if (dc1394_video_set_mode(cam, mode) != DC1394_SUCCESS) {
      return SourceStatus::Make(Code::kInvalidInput,
                                side + " camera refused video mode " + std::to_string(options_.width_px) + "x" +
                                    std::to_string(options_.height_px) + " " + IidcColorCodingName(options_.coding));
    }
    if (dc1394_video_set_framerate(cam, rate) != DC1394_SUCCESS) {
      return SourceStatus::Make(Code::kInvalidInput,
                                side + " camera refused " + std::to_string(options_.rate_hz) + " fps");
    }
    for (const IidcFeatureSetting& f : options_.features) {
      const dc1394feature_t feature = ToDc1394(f.feature);
      uint32_t lo = 0, hi = 0;
      if (dc1394_feature_set_mode(cam, feature, DC1394_FEATURE_MODE_MANUAL) != DC1394_SUCCESS ||
          dc1394_feature_get_boundaries(cam, feature, &lo, &hi) != DC1394_SUCCESS) {
        refused_.push_back(side + ": " + IidcFeatureName(f.feature) + " cannot be set manually");
        continue;
      }
      const dc1394error_t err =
          f.feature == IidcFeature::kWhiteBalance
              ? dc1394_feature_whitebalance_set_value(cam, IidcRawFromFraction(f.fraction, lo, hi),
                                                      IidcRawFromFraction(f.fraction2, lo, hi))
              : dc1394_feature_set_value(cam, feature, IidcRawFromFraction(f.fraction, lo, hi));
      if (err != DC1394_SUCCESS) refused_.push_back(side + ": " + IidcFeatureName(f.feature) + " value refused");
    }
    if (dc1394_capture_setup(cam, static_cast<uint32_t>(options_.dma_buffers), DC1394_CAPTURE_FLAGS_DEFAULT) !=
        DC1394_SUCCESS) {
      return SourceStatus::Make(Code::kUnavailable,
                                side + " camera: DMA capture setup failed (bandwidth or permissions)");
    }
    handles->capturing[s] = true;
  }
  handles_ = std::move(handles);
  return SourceStatus::Ok();
}

SourceStatus Dc1394StereoSource::Start() {
  if (!handles_) return SourceStatus::Make(Code::kNotOpen, "dc1394: Start before a successful Open");
  if (running_) return SourceStatus::Ok();
  pairs_.Reset(0.5 / options_.rate_hz);
  // Back-to-back transmission start: both cameras then run on the bus's shared cycle clock.
  for (int s = 0; s < 2; ++s) {
    if (dc1394_video_set_transmission(handles_->cams[s], DC1394_ON) != DC1394_SUCCESS) {
      return SourceStatus::Make(Code::kCameraGone,
                                std::string(s == 0 ? "left" : "right") + " camera did not start transmitting");
    }
  }
  running_ = true;
  for (int s = 0; s < 2; ++s) grabbers_[s] = std::thread(&Dc1394StereoSource::Grab, this, s);
  return SourceStatus::Ok();
}

void Dc1394StereoSource::Grab(int side) {
  dc1394camera_t* cam = handles_->cams[side];
  auto last = std::chrono::steady_clock::now();
  cv::Mat bgr;
  while (running_) {
    dc1394video_frame_t* frame = nullptr;
    if (dc1394_capture_dequeue(cam, DC1394_CAPTURE_POLICY_POLL, &frame) != DC1394_SUCCESS) {
      pairs_.MarkGone(std::string(side == 0 ? "left" : "right") + " IIDC camera stopped (capture error)");
      return;
    }
    if (!frame) {
      if (std::chrono::duration<double>(std::chrono::steady_clock::now() - last).count() > options_.timeout_s) {
        pairs_.MarkGone(std::string(side == 0 ? "left" : "right") + " IIDC camera sent no frame for " +
                        std::to_string(options_.timeout_s) + " s");
        return;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
      continue;
    }
    last = std::chrono::steady_clock::now();
    try {
      ConvertIidcToBgr(frame->image, frame->image_bytes, static_cast<int>(frame->size[0]),
                       static_cast<int>(frame->size[1]), options_.coding, &bgr);
    } catch (const Error&) {
      dc1394_capture_enqueue(cam, frame);
      continue;  // a short or corrupt DMA frame: dropped (counted by the pairer's partner)
    }
    const double t_s = static_cast<double>(frame->timestamp) * 1e-6;  // host time of DMA completion
    dc1394_capture_enqueue(cam, frame);
    pairs_.Push(side, t_s, bgr.clone());
  }
}

SourceStatus Dc1394StereoSource::Read(StereoFrame* frame, double timeout_s) {
  if (!handles_ || !running_) return SourceStatus::Make(Code::kNotOpen, "dc1394: Read before Start");
  return pairs_.Read(frame, timeout_s, "dc1394");
}

SourceStatus Dc1394StereoSource::Stop() {
  running_ = false;
  for (auto& t : grabbers_)
    if (t.joinable()) t.join();
  if (handles_)
    for (dc1394camera_t* cam : handles_->cams)
      if (cam) dc1394_video_set_transmission(cam, DC1394_OFF);
  return SourceStatus::Ok();
}

SourceInfo Dc1394StereoSource::Info() const {
  SourceInfo info;
  info.kind = SourceKind::kDc1394;
  info.description = description_.empty() ? "dc1394 (not open)" : description_;
  for (const std::string& r : refused_) info.description += "; " + r;
  info.width_px = options_.width_px;
  info.height_px = options_.height_px;
  info.rate_hz = options_.rate_hz;
  return info;
}

SourceCounters Dc1394StereoSource::Counters() const { return pairs_.Counters(); }

}  // namespace facecap
