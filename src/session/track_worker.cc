#include "facecap/session/track_worker.h"

#include <chrono>
#include <exception>

namespace facecap::session {
namespace {

std::string Join(const std::vector<std::string>& lines) {
  std::string out;
  for (const std::string& l : lines) out += (out.empty() ? "" : "; ") + l;
  return out;
}

}  // namespace

cv::Mat MaskOverlayBgra(const cv::Mat& score) {
  cv::Mat out(score.size(), CV_8UC4, cv::Scalar(0, 0, 0, 0));
  for (int y = 0; y < score.rows; ++y) {
    const uint8_t* s = score.ptr<uint8_t>(y);
    cv::Vec4b* o = out.ptr<cv::Vec4b>(y);
    for (int x = 0; x < score.cols; ++x)
      if (s[x]) o[x] = cv::Vec4b(255, 40, 255, static_cast<uint8_t>(110 + s[x] * 145 / 255));
  }
  return out;
}

TrackWorker::TrackWorker(std::unique_ptr<MarkerTracker> tracker) : tracker_(std::move(tracker)) {
  auto first = std::make_shared<TrackSnapshot>();
  first->stats = tracker_->stats();
  first->filter = tracker_->options().filter;
  first->predicate_name = tracker_->predicate().name();
  first->neutral_needed = tracker_->neutral().frames_needed();
  snapshot_ = first;
  thread_ = std::thread([this] { Run(); });
}

TrackWorker::~TrackWorker() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stop_ = true;
  }
  wake_.notify_all();
  if (thread_.joinable()) thread_.join();
}

void TrackWorker::SubmitFrame(StereoFrame frame, double capture_time_s) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (pending_ || frozen_) ++dropped_;
    if (frozen_) return;
    pending_ = std::move(frame);
    pending_capture_s_ = capture_time_s;
  }
  wake_.notify_one();
}

void TrackWorker::set_on_tracked(OnTracked on_tracked) {
  std::lock_guard<std::mutex> lock(mutex_);
  on_tracked_ = std::move(on_tracked);
}

void TrackWorker::Post(Command command) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    commands_.push_back(std::move(command));
  }
  wake_.notify_one();
}

void TrackWorker::SetFrozen(bool frozen) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (frozen_ == frozen) return;
    frozen_ = frozen;
    if (frozen) pending_.reset();
  }
  wake_.notify_one();
}

void TrackWorker::SetMaskRequested(bool requested) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (mask_requested_ == requested) return;
    mask_requested_ = requested;
  }
  wake_.notify_one();
}

std::shared_ptr<const TrackSnapshot> TrackWorker::Snapshot() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return snapshot_;
}

std::vector<TrackMessage> TrackWorker::TakeMessages() {
  std::lock_guard<std::mutex> lock(mutex_);
  std::vector<TrackMessage> out;
  out.swap(messages_);
  return out;
}

void TrackWorker::Message(bool error, const std::string& text) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (error) {
    if (text == last_error_) return;  // the same failure on every frame is reported once
    last_error_ = text;
  }
  messages_.push_back({error, text});
}

void TrackWorker::Publish(std::shared_ptr<TrackSnapshot> s) {
  s->stats = tracker_->stats();
  s->initialised = tracker_->initialised();
  s->neutral_collected = tracker_->neutral().frames_collected();
  s->neutral_needed = tracker_->neutral().frames_needed();
  s->neutral_ready = tracker_->neutral().ready();
  if (s->neutral_ready) s->neutral_in_head = tracker_->neutral().neutral_in_head();
  s->filter = tracker_->options().filter;
  s->predicate_name = tracker_->predicate().name();
  std::lock_guard<std::mutex> lock(mutex_);
  s->serial = (snapshot_ ? snapshot_->serial : 0) + 1;
  s->dropped = dropped_;
  s->frozen = frozen_;
  snapshot_ = std::move(s);
}

void TrackWorker::Run() {
  std::string last_warnings;
  for (;;) {
    std::deque<Command> commands;
    std::optional<StereoFrame> frame;
    bool want_mask = false;
    double capture_s = std::numeric_limits<double>::quiet_NaN();
    OnTracked on_tracked;
    std::shared_ptr<const TrackSnapshot> current;
    {
      std::unique_lock<std::mutex> lock(mutex_);
      wake_.wait(lock, [&] {
        const bool mask_missing = mask_requested_ && snapshot_ && snapshot_->has_frame && snapshot_->mask_left.empty();
        return stop_ || pending_ || !commands_.empty() || mask_missing;
      });
      if (stop_) return;
      commands.swap(commands_);
      frame.swap(pending_);
      capture_s = pending_capture_s_;
      on_tracked = on_tracked_;
      want_mask = mask_requested_;
      current = snapshot_;
    }
    bool republish = !commands.empty();
    for (Command& command : commands) {
      try {
        const std::string text = command(*tracker_);
        if (!text.empty()) Message(false, text);
      } catch (const std::exception& e) {
        Message(true, std::string("tracking: ") + e.what());
      }
    }
    if (frame) {
      auto s = std::make_shared<TrackSnapshot>();
      const auto t0 = std::chrono::steady_clock::now();
      try {
        s->result = tracker_->Process(*frame);
      } catch (const std::exception& e) {
        Message(true, std::string("tracking frame ") + std::to_string(frame->index) + ": " + e.what());
        continue;
      }
      s->process_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
      s->capture_time_s = capture_s;
      if (on_tracked) on_tracked(s->result, capture_s);  // before the masks: the live path first
      if (want_mask) {
        s->mask_left = MaskOverlayBgra(tracker_->predicate().Mask(frame->left));
        s->mask_right = MaskOverlayBgra(tracker_->predicate().Mask(frame->right));
      }
      s->frame = std::move(*frame);
      s->has_frame = true;
      s->processed = current->processed + 1;
      const std::string warnings = Join(s->result.warnings);
      if (warnings != last_warnings) {
        if (!warnings.empty()) Message(false, "tracking: " + warnings);
        last_warnings = warnings;
      }
      Publish(std::move(s));
      continue;
    }
    if (current && current->has_frame && ((want_mask && current->mask_left.empty()) || republish)) {
      // The same frame again, with masks or the state after the commands.
      auto s = std::make_shared<TrackSnapshot>(*current);
      if (want_mask && (s->mask_left.empty() || republish)) {
        s->mask_left = MaskOverlayBgra(tracker_->predicate().Mask(s->frame.left));
        s->mask_right = MaskOverlayBgra(tracker_->predicate().Mask(s->frame.right));
      }
      Publish(std::move(s));
    } else if (republish) {
      auto s = std::make_shared<TrackSnapshot>(current ? *current : TrackSnapshot{});
      Publish(std::move(s));
    }
  }
}

}  // namespace facecap::session
