#include "facecap/session/log.h"

#include <cstdio>
#include <ctime>

namespace facecap::session {

void Log::Add(LogLevel level, const std::string& text) {
  std::time_t now = std::time(nullptr);
  char stamp[16];
  std::strftime(stamp, sizeof(stamp), "%H:%M:%S", std::localtime(&now));
  std::lock_guard<std::mutex> lock(mutex_);
  entries_.push_back({level, stamp, text});
  if (level == LogLevel::kError) pending_errors_.push_back(text);
  if (!echo_) return;
  FILE* out = level == LogLevel::kInfo ? stdout : stderr;
  std::fprintf(out, "[%s] %s%s\n", stamp,
               level == LogLevel::kError     ? "error: "
               : level == LogLevel::kWarning ? "warning: "
                                             : "",
               text.c_str());
  std::fflush(out);  // a line at a time, also into a pipe or a file (tee, tests that watch the log)
}

void Log::SetEcho(bool echo) {
  std::lock_guard<std::mutex> lock(mutex_);
  echo_ = echo;
}

std::vector<LogEntry> Log::Snapshot() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return entries_;
}

std::string Log::TakePendingError() {
  std::lock_guard<std::mutex> lock(mutex_);
  if (pending_errors_.empty()) return {};
  std::string e = pending_errors_.front();
  pending_errors_.erase(pending_errors_.begin());
  return e;
}

}  // namespace facecap::session
