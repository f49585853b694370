#include "facecap/perform/keyframe_plan.h"

#include <cmath>
#include <string>

#include "facecap/core/error.h"

namespace facecap::perform {

std::vector<int> EvenlySpacedKeyframes(int frames, int max_keys) {
  if (frames < 0 || max_keys < 0)
    throw Error("EvenlySpacedKeyframes: frames (" + std::to_string(frames) + ") and max_keys (" +
                std::to_string(max_keys) + ") must be >= 0");
  std::vector<int> keys;
  if (max_keys == 0 || max_keys >= frames) {
    for (int i = 0; i < frames; ++i) keys.push_back(i);
    return keys;
  }
  if (max_keys == 1) return {0};
  for (int k = 0; k < max_keys; ++k) {
    const int i = static_cast<int>(std::lround(static_cast<double>(k) * (frames - 1) / (max_keys - 1)));
    if (keys.empty() || keys.back() != i) keys.push_back(i);
  }
  return keys;
}

}  // namespace facecap::perform
