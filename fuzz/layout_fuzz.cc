// Both marker layout readers (tracking's and the synthetic subject's) on arbitrary JSON text.
#include "facecap/capture/marker_layout.h"
#include "facecap/core/json_file.h"
#include "facecap/tracking/marker_layout.h"
#include "fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  nlohmann::json j;
  try {
    j = facecap::ParseJsonText(facecap::fuzz::Text(data, size), "fuzz");
  } catch (const facecap::Error&) {
    return 0;
  }
  try {
    facecap::MarkerLayoutFromJson(j, "fuzz");
  } catch (const facecap::Error&) {
  }
  try {
    facecap::MarkerSpecsFromJson(j, "fuzz");
  } catch (const facecap::Error&) {
  }
  return 0;
}
