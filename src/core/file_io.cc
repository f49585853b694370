#include "facecap/core/file_io.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>

#include "facecap/core/error.h"

namespace facecap {

void WriteFileBytes(const std::string& path, const void* bytes, size_t size, bool sync) {
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) throw Error(path + ": cannot create (" + std::strerror(errno) + ")");
  const char* p = static_cast<const char*>(bytes);
  size_t left = size;
  while (left > 0) {
    const ssize_t n = ::write(fd, p, left);
    if (n < 0) {
      if (errno == EINTR) continue;
      const int err = errno;
      ::close(fd);
      throw Error(path + ": write failed (" + std::strerror(err) + ")");
    }
    p += n;
    left -= static_cast<size_t>(n);
  }
  if (sync && ::fsync(fd) != 0) {
    const int err = errno;
    ::close(fd);
    throw Error(path + ": fsync failed (" + std::strerror(err) + ")");
  }
  if (::close(fd) != 0) throw Error(path + ": close failed (" + std::strerror(errno) + ")");
}

void RenameFile(const std::string& from, const std::string& to) {
  if (std::rename(from.c_str(), to.c_str()) != 0) {
    throw Error(to + ": cannot rename from " + from + " (" + std::strerror(errno) + ")");
  }
}

void WriteFileAtomically(const std::string& path, const std::string& bytes, bool sync) {
  const std::string tmp = path + ".tmp" + std::to_string(::getpid());
  try {
    WriteFileBytes(tmp, bytes.data(), bytes.size(), sync);
    RenameFile(tmp, path);
  } catch (const Error& e) {
    std::remove(tmp.c_str());
    throw Error(std::string(e.what()) + "; " + path + " is unchanged");
  }
}

std::string ReadFileText(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(path + ": cannot open for reading");
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

}  // namespace facecap
