// Writing files so that a failure is reported, never ignored (a full disk names the file and the
// system error), and replacing files atomically, so a reader or a crash sees the old file or the
// new one, never half of one. Every file facecap writes goes through here (issue 15).
//
// The one atomic writer: bytes go to a temporary file in the target's own folder
// ("<name>.facecap-partial-<pid>-<n>", so a leftover says what it is), which is flushed, fsynced
// and renamed over the target; the folder is fsynced after the rename. A writer that is destroyed
// without Commit() (an exception, a failed frame) removes its temporary and leaves the target as
// it was. Temporaries left by a process that no longer runs (kill -9, power loss) are removed the
// next time that target is written.
#pragma once

#include <cstddef>
#include <string>

namespace facecap {

// Streams one file atomically. Not copyable; movable.
class AtomicFileWriter {
 public:
  AtomicFileWriter() = default;
  // Creates the temporary beside `path`. Throws facecap::Error naming `path` and the system error
  // (a missing folder, no permission).
  explicit AtomicFileWriter(const std::string& path);
  ~AtomicFileWriter();  // without Commit(): the temporary is removed, `path` untouched
  AtomicFileWriter(AtomicFileWriter&& other) noexcept;
  AtomicFileWriter& operator=(AtomicFileWriter&& other) noexcept;
  AtomicFileWriter(const AtomicFileWriter&) = delete;
  AtomicFileWriter& operator=(const AtomicFileWriter&) = delete;

  // Appends bytes (buffered). Throws facecap::Error on a failed write ("x.csv: write failed (No
  // space left on device); x.csv is unchanged"); the temporary is then removed.
  void Write(const void* bytes, size_t size);
  void Write(const std::string& bytes) { Write(bytes.data(), bytes.size()); }
  // Flushes, fsyncs, closes and renames the temporary over the target. Throws facecap::Error on
  // any failure, after which the target is unchanged and the temporary removed.
  void Commit();
  // Drops what was written: the temporary is removed, the target untouched. Never throws.
  void Abandon() noexcept;

  bool is_open() const { return fd_ >= 0; }
  const std::string& path() const { return path_; }
  const std::string& temporary_path() const { return tmp_; }
  size_t bytes_written() const { return written_ + buffer_.size(); }

 private:
  void Flush();
  [[noreturn]] void Fail(const std::string& what, int err);

  std::string path_, tmp_;
  int fd_ = -1;
  std::string buffer_;
  size_t written_ = 0;
};

// Writes `bytes` to `path` (created or truncated) in place, not atomically: for files that are new
// by construction (a take's frames, renamed by the caller). Throws facecap::Error naming the file
// and the system error ("left/000012.png: write failed (No space left on device)"). fsync when `sync`.
void WriteFileBytes(const std::string& path, const void* bytes, size_t size, bool sync = false);
// Writes `bytes` to `path` through an AtomicFileWriter. On failure any existing file at `path` is
// untouched and facecap::Error says why. The data are always fsynced before the rename (a rename
// of unsynced data can leave an empty file after a crash); `sync` is kept for callers' clarity.
void WriteFileAtomically(const std::string& path, const std::string& bytes, bool sync = true);
// Renames, throwing facecap::Error on failure.
void RenameFile(const std::string& from, const std::string& to);
// The whole file; throws facecap::Error naming the file when it cannot be read.
std::string ReadFileText(const std::string& path);

// The temporaries' marker in a file name: "<name>.facecap-partial-<pid>-<n>".
constexpr const char* kPartialFileMarker = ".facecap-partial-";
// Removes the temporaries of `path` whose writing process has ended; returns how many. Never throws.
int RemoveStalePartialFiles(const std::string& path) noexcept;

}  // namespace facecap
