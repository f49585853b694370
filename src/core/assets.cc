#include "facecap/core/assets.h"

#include <cstdlib>

namespace facecap {

std::string AssetsDirectory() {
  if (const char* env = std::getenv("FACECAP_ASSETS"); env && *env) return env;
  return FACECAP_SOURCE_DIR_VALUE "/assets";
}

std::string AssetPath(const std::string& relative) { return AssetsDirectory() + "/" + relative; }

std::string ShaderDirectory() {
  if (const char* env = std::getenv("FACECAP_SHADERS"); env && *env) return env;
  return FACECAP_SOURCE_DIR_VALUE "/shaders";
}

std::string SourceDirectory() { return FACECAP_SOURCE_DIR_VALUE; }

}  // namespace facecap
