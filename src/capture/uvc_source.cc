#include "facecap/capture/uvc_source.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <opencv2/imgproc.hpp>
#include <regex>

#include "facecap/core/error.h"

namespace facecap {

using Code = SourceStatus::Code;
using Clock = std::chrono::steady_clock;

void UvcOptions::Check() const {
  if (left_device < 0 || right_device < 0) throw Error("uvc: device numbers must be >= 0");
  if (left_device == right_device) throw Error("uvc: left and right must be different devices");
  if (width_px <= 0 || height_px <= 0) throw Error("uvc: width and height must be > 0");
  if (!(rate_hz > 0)) throw Error("uvc: rate_hz must be > 0");
  if (!fourcc.empty() && fourcc.size() != 4) throw Error("uvc: fourcc must be 4 characters");
  if (!(gone_after_s > 0)) throw Error("uvc: gone_after_s must be > 0");
}

std::vector<UvcDevice> ListUvcDevices() {
  std::vector<UvcDevice> out;
  const std::filesystem::path root("/sys/class/video4linux");
  std::error_code ec;
  if (!std::filesystem::is_directory(root, ec)) return out;
  const std::regex pattern("video([0-9]+)");
  for (const auto& entry : std::filesystem::directory_iterator(root, ec)) {
    std::smatch m;
    const std::string name = entry.path().filename().string();
    if (!std::regex_match(name, m, pattern)) continue;
    UvcDevice d;
    d.index = std::stoi(m[1]);
    std::ifstream in(entry.path() / "name");
    std::getline(in, d.name);
    out.push_back(d);
  }
  std::sort(out.begin(), out.end(), [](const UvcDevice& a, const UvcDevice& b) { return a.index < b.index; });
  return out;
}

UvcStereoSource::UvcStereoSource(UvcOptions options) : options_(std::move(options)) { options_.Check(); }

UvcStereoSource::~UvcStereoSource() { UvcStereoSource::Stop(); }  // this class's own (no dispatch in a destructor)

SourceStatus UvcStereoSource::Open() {
  refused_.clear();
  const int devices[2] = {options_.left_device, options_.right_device};
  const char* sides[2] = {"left", "right"};
  for (int s = 0; s < 2; ++s) {
    cv::VideoCapture& cam = cams_[s];
    const std::string node = "/dev/video" + std::to_string(devices[s]);
    if (!std::filesystem::exists(node) || !cam.open(devices[s], cv::CAP_V4L2)) {
      return SourceStatus::Make(Code::kUnavailable, std::string(sides[s]) + " camera: cannot open " + node +
                                                        " through V4L2 (not present, busy, or no permission)");
    }
    auto request = [&](int prop, double value, const std::string& what, double tolerance) {
      const bool accepted = cam.set(prop, value);
      const double now = cam.get(prop);
      if (!accepted || std::abs(now - value) > tolerance) {
        refused_.push_back(std::string(sides[s]) + " (" + node + "): " + what + " refused (driver reports " +
                           std::to_string(now) + ")");
      }
    };
    if (!options_.fourcc.empty()) {
      const std::string& f = options_.fourcc;
      request(cv::CAP_PROP_FOURCC, cv::VideoWriter::fourcc(f[0], f[1], f[2], f[3]), "pixel format " + f, 0.5);
    }
    request(cv::CAP_PROP_FRAME_WIDTH, options_.width_px, "width " + std::to_string(options_.width_px), 0.5);
    request(cv::CAP_PROP_FRAME_HEIGHT, options_.height_px, "height " + std::to_string(options_.height_px), 0.5);
    request(cv::CAP_PROP_FPS, options_.rate_hz, "rate " + std::to_string(options_.rate_hz) + " Hz", 0.5);
    // V4L2 exposure_auto menu: 1 = manual, 3 = aperture priority (OpenCV passes it through).
    if (options_.manual_exposure) request(cv::CAP_PROP_AUTO_EXPOSURE, 1, "auto exposure off", 0.01);
    if (options_.exposure >= 0) request(cv::CAP_PROP_EXPOSURE, options_.exposure, "exposure", 1.0);
    if (options_.autofocus_off) request(cv::CAP_PROP_AUTOFOCUS, 0, "autofocus off", 0.01);
    if (options_.auto_white_balance_off) request(cv::CAP_PROP_AUTO_WB, 0, "auto white balance off", 0.01);
  }
  width_px_ = static_cast<int>(cams_[0].get(cv::CAP_PROP_FRAME_WIDTH));
  height_px_ = static_cast<int>(cams_[0].get(cv::CAP_PROP_FRAME_HEIGHT));
  const int rw = static_cast<int>(cams_[1].get(cv::CAP_PROP_FRAME_WIDTH));
  const int rh = static_cast<int>(cams_[1].get(cv::CAP_PROP_FRAME_HEIGHT));
  if (rw != width_px_ || rh != height_px_) {
    return SourceStatus::Make(Code::kInvalidInput, "uvc: the cameras deliver different sizes (" +
                                                       std::to_string(width_px_) + "x" + std::to_string(height_px_) +
                                                       " vs " + std::to_string(rw) + "x" + std::to_string(rh) + ")");
  }
  rate_hz_ = cams_[0].get(cv::CAP_PROP_FPS);
  if (!(rate_hz_ > 0)) rate_hz_ = options_.rate_hz;
  open_ = true;
  return SourceStatus::Ok();
}

SourceStatus UvcStereoSource::Start() {
  if (!open_) return SourceStatus::Make(Code::kNotOpen, "uvc: Start before a successful Open");
  if (running_) return SourceStatus::Ok();
  pairs_.Reset(0.5 / rate_hz_);
  running_ = true;
  for (int s = 0; s < 2; ++s) grabbers_[s] = std::thread(&UvcStereoSource::Grab, this, s);
  return SourceStatus::Ok();
}

void UvcStereoSource::Grab(int side) {
  cv::Mat image;
  auto last_frame = Clock::now();
  while (running_) {
    if (!cams_[side].read(image) || image.empty()) {
      if (std::chrono::duration<double>(Clock::now() - last_frame).count() > options_.gone_after_s) {
        pairs_.MarkGone(std::string(side == 0 ? "left" : "right") + " camera (/dev/video" +
                        std::to_string(side == 0 ? options_.left_device : options_.right_device) +
                        ") stopped delivering frames");
        return;
      }
      continue;
    }
    last_frame = Clock::now();
    // V4L2 buffer timestamps are CLOCK_MONOTONIC, like steady_clock; fall back to arrival time.
    const double pos_ms = cams_[side].get(cv::CAP_PROP_POS_MSEC);
    const double now_s = std::chrono::duration<double>(Clock::now().time_since_epoch()).count();
    const double t_s = pos_ms > 0 && std::abs(pos_ms * 1e-3 - now_s) < 5.0 ? pos_ms * 1e-3 : now_s;
    cv::Mat bgr;
    if (image.type() == CV_8UC3)
      bgr = image.clone();
    else if (image.type() == CV_8UC1)
      cv::cvtColor(image, bgr, cv::COLOR_GRAY2BGR);
    else
      continue;
    pairs_.Push(side, t_s, std::move(bgr));
  }
}

SourceStatus UvcStereoSource::Read(StereoFrame* frame, double timeout_s) {
  if (!open_ || !running_) {
    return SourceStatus::Make(Code::kNotOpen, "uvc: Read before Start");
  }
  return pairs_.Read(frame, timeout_s, "uvc");
}

SourceStatus UvcStereoSource::Stop() {
  running_ = false;
  for (auto& t : grabbers_)
    if (t.joinable()) t.join();
  return SourceStatus::Ok();
}

SourceInfo UvcStereoSource::Info() const {
  SourceInfo info;
  info.kind = SourceKind::kUvc;
  info.description =
      "uvc /dev/video" + std::to_string(options_.left_device) + ", /dev/video" + std::to_string(options_.right_device);
  for (const std::string& r : refused_) info.description += "; " + r;
  info.width_px = width_px_;
  info.height_px = height_px_;
  info.rate_hz = rate_hz_;
  return info;
}

SourceCounters UvcStereoSource::Counters() const { return pairs_.Counters(); }

}  // namespace facecap
