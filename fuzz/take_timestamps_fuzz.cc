// A take's timestamps.csv (capture/take_format.h) on arbitrary bytes, in a per-process take folder.
#include <sys/stat.h>

#include "facecap/capture/take_format.h"
#include "fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const char* tmp = std::getenv("TMPDIR");
  const std::string dir = std::string(tmp && *tmp ? tmp : "/tmp") + "/facecap_fuzz_take_" + std::to_string(::getpid());
  ::mkdir(dir.c_str(), 0755);
  FILE* f = std::fopen(facecap::TakeTimestampsPath(dir).c_str(), "wb");
  if (!f) std::abort();
  if (size > 0 && std::fwrite(data, 1, size, f) != size) std::abort();
  std::fclose(f);
  try {
    facecap::ReadTakeTimestamps(dir);
  } catch (const facecap::Error&) {
  }
  return 0;
}
