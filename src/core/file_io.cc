#include "facecap/core/file_io.h"

#include <dirent.h>
#include <fcntl.h>
#include <signal.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>

#include "facecap/core/error.h"

namespace facecap {
namespace {

constexpr size_t kBufferBytes = 1 << 16;

std::string Folder(const std::string& path) {
  const size_t slash = path.find_last_of('/');
  if (slash == std::string::npos) return ".";
  return slash == 0 ? "/" : path.substr(0, slash);
}

std::string BaseName(const std::string& path) {
  const size_t slash = path.find_last_of('/');
  return slash == std::string::npos ? path : path.substr(slash + 1);
}

std::string SystemError(int err) { return std::strerror(err); }

// fsync of the folder makes the rename itself durable; a failure here is not fatal (some file
// systems refuse fsync on folders), the data are already synced.
void SyncFolder(const std::string& folder) {
  const int fd = ::open(folder.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0) return;
  (void)::fsync(fd);
  ::close(fd);
}

}  // namespace

int RemoveStalePartialFiles(const std::string& path) noexcept {
  const std::string folder = Folder(path);
  const std::string prefix = BaseName(path) + kPartialFileMarker;
  int removed = 0;
  DIR* dir = ::opendir(folder.c_str());
  if (!dir) return 0;
  while (const dirent* entry = ::readdir(dir)) {
    const std::string name = entry->d_name;
    if (name.compare(0, prefix.size(), prefix) != 0) continue;
    const long pid = std::strtol(name.c_str() + prefix.size(), nullptr, 10);
    if (pid <= 0) continue;
    // The writer still runs (or the pid is someone else's now: left alone, harmless).
    if (::kill(static_cast<pid_t>(pid), 0) == 0 || errno == EPERM) continue;
    if (std::remove((folder + "/" + name).c_str()) == 0) ++removed;
  }
  ::closedir(dir);
  return removed;
}

AtomicFileWriter::AtomicFileWriter(const std::string& path) : path_(path) {
  if (path.empty()) throw Error("cannot write a file with an empty name");
  RemoveStalePartialFiles(path);
  static std::atomic<unsigned> sequence{0};
  tmp_ = path + kPartialFileMarker + std::to_string(::getpid()) + "-" + std::to_string(sequence++);
  fd_ = ::open(tmp_.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0644);
  if (fd_ < 0) {
    const int err = errno;
    tmp_.clear();
    throw Error(path + ": cannot create (" + SystemError(err) + ")");
  }
  buffer_.reserve(kBufferBytes);
}

AtomicFileWriter::~AtomicFileWriter() { Abandon(); }

AtomicFileWriter::AtomicFileWriter(AtomicFileWriter&& o) noexcept
    : path_(std::move(o.path_)),
      tmp_(std::move(o.tmp_)),
      fd_(o.fd_),
      buffer_(std::move(o.buffer_)),
      written_(o.written_) {
  o.fd_ = -1;
  o.tmp_.clear();
}

AtomicFileWriter& AtomicFileWriter::operator=(AtomicFileWriter&& o) noexcept {
  if (this != &o) {
    Abandon();
    path_ = std::move(o.path_);
    tmp_ = std::move(o.tmp_);
    fd_ = o.fd_;
    buffer_ = std::move(o.buffer_);
    written_ = o.written_;
    o.fd_ = -1;
    o.tmp_.clear();
  }
  return *this;
}

void AtomicFileWriter::Abandon() noexcept {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
  if (!tmp_.empty()) std::remove(tmp_.c_str());
  tmp_.clear();
  buffer_.clear();
}

void AtomicFileWriter::Fail(const std::string& what, int err) {
  Abandon();
  throw Error(path_ + ": " + what + " (" + SystemError(err) + "); " + path_ + " is unchanged");
}

void AtomicFileWriter::Flush() {
  const char* p = buffer_.data();
  size_t left = buffer_.size();
  while (left > 0) {
    const ssize_t n = ::write(fd_, p, left);
    if (n < 0) {
      if (errno == EINTR) continue;
      Fail("write failed", errno);
    }
    if (n == 0) Fail("write failed", ENOSPC);
    p += n;
    left -= static_cast<size_t>(n);
    written_ += static_cast<size_t>(n);
  }
  buffer_.clear();
}

void AtomicFileWriter::Write(const void* bytes, size_t size) {
  if (fd_ < 0) throw Error(path_ + ": write after the file was committed or abandoned");
  const char* p = static_cast<const char*>(bytes);
  if (buffer_.size() + size > kBufferBytes) Flush();
  if (size >= kBufferBytes) {  // large blocks go straight through
    buffer_.assign(p, size);
    Flush();
    return;
  }
  buffer_.append(p, size);
}

void AtomicFileWriter::Commit() {
  if (fd_ < 0) throw Error(path_ + ": commit after the file was committed or abandoned");
  Flush();
  if (::fsync(fd_) != 0) Fail("fsync failed", errno);
  const int fd = fd_;
  fd_ = -1;
  if (::close(fd) != 0) Fail("close failed", errno);
  if (std::rename(tmp_.c_str(), path_.c_str()) != 0) Fail("cannot replace the file", errno);
  tmp_.clear();
  SyncFolder(Folder(path_));
}

void WriteFileBytes(const std::string& path, const void* bytes, size_t size, bool sync) {
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) throw Error(path + ": cannot create (" + SystemError(errno) + ")");
  const char* p = static_cast<const char*>(bytes);
  size_t left = size;
  while (left > 0) {
    const ssize_t n = ::write(fd, p, left);
    if (n <= 0) {
      if (n < 0 && errno == EINTR) continue;
      const int err = n < 0 ? errno : ENOSPC;
      ::close(fd);
      throw Error(path + ": write failed (" + SystemError(err) + ")");
    }
    p += n;
    left -= static_cast<size_t>(n);
  }
  if (sync && ::fsync(fd) != 0) {
    const int err = errno;
    ::close(fd);
    throw Error(path + ": fsync failed (" + SystemError(err) + ")");
  }
  if (::close(fd) != 0) throw Error(path + ": close failed (" + SystemError(errno) + ")");
}

void RenameFile(const std::string& from, const std::string& to) {
  if (std::rename(from.c_str(), to.c_str()) != 0) {
    throw Error(to + ": cannot rename from " + from + " (" + SystemError(errno) + ")");
  }
}

void WriteFileAtomically(const std::string& path, const std::string& bytes, bool /*sync*/) {
  AtomicFileWriter out(path);
  out.Write(bytes);
  out.Commit();
}

std::string ReadFileText(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(path + ": cannot open for reading");
  std::ostringstream ss;
  ss << in.rdbuf();
  if (in.bad()) throw Error(path + ": read failed");
  return ss.str();
}

}  // namespace facecap
