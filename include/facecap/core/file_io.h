// Writing files so that a failure is reported, never ignored (a full disk names the file and the
// system error), and replacing files atomically (temp file + rename), so a reader or a crash sees
// the old file or the new one, never half of one. Every saver in facecap goes through here.
#pragma once

#include <string>

namespace facecap {

// Writes `bytes` to `path` (created or truncated). Throws facecap::Error naming the file and the
// system error ("left/000012.png: write failed (No space left on device)"). fsync when `sync`.
void WriteFileBytes(const std::string& path, const void* bytes, size_t size, bool sync = false);
// Writes to a temporary file beside `path`, then renames it over `path`. On failure the temporary
// file is removed, any existing file at `path` is untouched, and facecap::Error says why.
void WriteFileAtomically(const std::string& path, const std::string& bytes, bool sync = false);
// Renames, throwing facecap::Error on failure.
void RenameFile(const std::string& from, const std::string& to);
// The whole file; throws facecap::Error naming the file when it cannot be read.
std::string ReadFileText(const std::string& path);

}  // namespace facecap
