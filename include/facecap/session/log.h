// The project's message log (the studio shows it in its bottom strip): thread-safe, so jobs on
// worker threads can write to it.
#pragma once

#include <mutex>
#include <string>
#include <vector>

namespace facecap::session {

enum class LogLevel { kInfo, kWarning, kError };

struct LogEntry {
  LogLevel level;
  std::string time;  // HH:MM:SS
  std::string text;
};

class Log {
 public:
  void Add(LogLevel level, const std::string& text);
  void Info(const std::string& text) { Add(LogLevel::kInfo, text); }
  void Warning(const std::string& text) { Add(LogLevel::kWarning, text); }
  // Errors also raise the modal until the user dismisses it.
  void Error(const std::string& text) { Add(LogLevel::kError, text); }
  // Each entry is also printed (info on stdout, warnings and errors on stderr) unless switched off:
  // the command-line tools print their own messages and keep the log to themselves.
  void SetEcho(bool echo);
  std::vector<LogEntry> Snapshot() const;
  // The oldest error not yet shown in the modal, taken off the queue; empty when none.
  std::string TakePendingError();

 private:
  mutable std::mutex mutex_;
  std::vector<LogEntry> entries_;
  std::vector<std::string> pending_errors_;
  bool echo_ = true;
};

}  // namespace facecap::session
