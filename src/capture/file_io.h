// Internal: POSIX file writing with errno-accurate errors (a full disk must be reported, not
// ignored), and atomic replacement (temp file + rename) for metadata.
#pragma once

#include <string>
#include <vector>

namespace facecap::capture_internal {

// Writes `bytes` to `path` (created or truncated). Throws facecap::Error naming the file and the
// system error ("left/000012.png: No space left on device"). fsync when `sync` is set.
void WriteFileBytes(const std::string& path, const void* bytes, size_t size, bool sync);
// Writes to path + ".tmp" then renames over `path`: readers see the old or the new file, never a
// partial one.
void WriteFileAtomically(const std::string& path, const std::string& text, bool sync);
// Renames, throwing facecap::Error on failure.
void RenameFile(const std::string& from, const std::string& to);
// Whole file as a string; throws facecap::Error naming the file when it cannot be read.
std::string ReadFileText(const std::string& path);

}  // namespace facecap::capture_internal
