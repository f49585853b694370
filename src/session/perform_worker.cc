#include "facecap/session/perform_worker.h"

namespace facecap::session {

PerformWorker::PerformWorker(PerformConfig config) : config_(std::move(config)) {
  pipeline_ = std::make_unique<perform::PerformancePipeline>(*config_.face, config_.correspondences, config_.rbf,
                                                             config_.neutral_in_head_mm, config_.options);
  try {
    arkit_ = std::make_unique<perform::ArkitMapper>(*config_.face, config_.correspondences);
  } catch (const std::exception& e) {
    error_ = std::string("ARKit channels: ") + e.what();  // the rest of the frame is still solved
  }
  if (config_.character) {
    std::vector<int> marker_vertices(config_.correspondences.marker_count(), -1);
    for (int m = 0; m < config_.correspondences.marker_count(); ++m)
      if (const auto v = config_.correspondences.VertexOf(m)) marker_vertices[m] = *v;
    shape_solver_ = std::make_unique<perform::BlendshapeSolver>(*config_.character, std::move(marker_vertices));
  }
  head_ = perform::HeadMotion(
      perform::MeshFromHead(config_.neutral_in_head_mm, config_.correspondences, config_.face->rest().positions_mm));
  thread_ = std::thread([this] { Run(); });
}

void PerformWorker::RestartHead() {
  std::lock_guard<std::mutex> lock(mutex_);
  restart_head_ = true;
}

PerformWorker::~PerformWorker() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stop_ = true;
  }
  wake_.notify_all();
  if (thread_.joinable()) thread_.join();
}

void PerformWorker::Submit(PerformInput input) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (pending_.size() >= kMaxPending) {
      input.reset = input.reset || pending_.front().reset;
      pending_.pop_front();
      ++dropped_;
    }
    pending_.push_back(std::move(input));
  }
  wake_.notify_one();
}

std::vector<PerformOutput> PerformWorker::TakeResults() {
  std::lock_guard<std::mutex> lock(mutex_);
  std::vector<PerformOutput> out;
  out.swap(results_);
  return out;
}

int64_t PerformWorker::processed() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return processed_;
}

int64_t PerformWorker::dropped() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return dropped_;
}

std::string PerformWorker::TakeError() {
  std::lock_guard<std::mutex> lock(mutex_);
  std::string e;
  e.swap(error_);
  return e;
}

void PerformWorker::Run() {
  for (;;) {
    PerformInput input;
    bool restart_head = false;
    {
      std::unique_lock<std::mutex> lock(mutex_);
      wake_.wait(lock, [this] { return stop_ || !pending_.empty(); });
      if (stop_) return;
      input = std::move(pending_.front());
      pending_.pop_front();
      std::swap(restart_head, restart_head_);
    }
    try {
      if (input.reset) {
        pipeline_->Reset();
        if (shape_solver_) shape_solver_->Reset();
      }
      if (restart_head) head_.Reset();
      PerformOutput out;
      out.frame = pipeline_->Process(input.markers_in_head_mm, input.index, input.time_s, input.capture_time_s);
      out.markers_in_head_mm = std::move(input.markers_in_head_mm);
      out.head = head_.Add(input.camera_from_head);
      if (arkit_) out.arkit = arkit_->Map(out.frame);
      if (shape_solver_) {  // the character's own shapes from the same targets, the ARKit channels as the prior
        out.character_weights = shape_solver_->Solve(out.frame.targets_mm, out.arkit ? &*out.arkit : nullptr).weights;
        out.frame.positions_mm = config_.character->PositionsFor(out.character_weights);
      }
      if (config_.on_solved) config_.on_solved(out);
      std::lock_guard<std::mutex> lock(mutex_);
      if (results_.size() >= 1024) {  // the UI stopped collecting: keep the newest
        results_.erase(results_.begin());
        ++dropped_;
      }
      results_.push_back(std::move(out));
      ++processed_;
    } catch (const std::exception& e) {
      std::lock_guard<std::mutex> lock(mutex_);
      error_ = std::string("frame ") + std::to_string(input.index) + ": " + e.what();
    }
  }
}

}  // namespace facecap::session
