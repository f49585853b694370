// Shared by the libFuzzer targets: the input as a file (the loaders read paths) and the rule that
// a loader may only fail with facecap::Error; anything else (a crash, a sanitizer report, another
// exception, a hang, runaway memory) is a finding.
#pragma once

#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <string>

#include "facecap/core/error.h"

namespace facecap::fuzz {

// Writes the input to a per-process scratch file with extension `ext` and returns its path.
inline std::string InputFile(const uint8_t* data, size_t size, const std::string& ext) {
  const char* dir = std::getenv("TMPDIR");
  const std::string path =
      std::string(dir && *dir ? dir : "/tmp") + "/facecap_fuzz_" + std::to_string(::getpid()) + ext;
  FILE* f = std::fopen(path.c_str(), "wb");
  if (!f) std::abort();
  if (size > 0 && std::fwrite(data, 1, size, f) != size) std::abort();
  std::fclose(f);
  return path;
}

inline std::string Text(const uint8_t* data, size_t size) {
  return std::string(reinterpret_cast<const char*>(data), size);
}

}  // namespace facecap::fuzz

// Defines the fuzz entry point around a body that reads `path` (a file holding the input).
#define FACECAP_FUZZ_FILE(ext, body)                                        \
  extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) { \
    const std::string path = ::facecap::fuzz::InputFile(data, size, ext);   \
    try {                                                                   \
      body;                                                                 \
    } catch (const ::facecap::Error&) {                                     \
    }                                                                       \
    return 0;                                                               \
  }

// Same, for a body that reads `text` (the input as a string).
#define FACECAP_FUZZ_TEXT(body)                                             \
  extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) { \
    const std::string text = ::facecap::fuzz::Text(data, size);             \
    try {                                                                   \
      body;                                                                 \
    } catch (const ::facecap::Error&) {                                     \
    }                                                                       \
    return 0;                                                               \
  }
