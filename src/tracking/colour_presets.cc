#include "facecap/tracking/colour_presets.h"

#include <algorithm>
#include <random>

#include "facecap/core/error.h"

namespace facecap {
namespace {

// Reflectance (BGR, 0..255 at full exposure) under a random light: gain, tint, noise.
cv::Vec3b Lit(const cv::Vec3f& bgr, std::mt19937& rng, float gain_lo, float gain_hi) {
  std::uniform_real_distribution<float> gain(gain_lo, gain_hi), tint(-0.08f, 0.08f);
  std::normal_distribution<float> noise(0.f, 5.f);
  const float g = gain(rng), t = tint(rng);
  const float scale[3] = {g * (1 - t), g, g * (1 + t)};  // warm light: more red, less blue
  cv::Vec3b out;
  for (int i = 0; i < 3; ++i) out[i] = cv::saturate_cast<uint8_t>(bgr[i] * scale[i] + noise(rng));
  return out;
}

}  // namespace

const char* StickerColourName(StickerColour colour) {
  switch (colour) {
    case StickerColour::kBlue: return "blue";
    case StickerColour::kGreen: return "green";
    case StickerColour::kRed: return "red";
    case StickerColour::kYellow: return "yellow";
  }
  return "?";
}

StickerColour StickerColourFromName(const std::string& name) {
  for (StickerColour c : {StickerColour::kBlue, StickerColour::kGreen, StickerColour::kRed, StickerColour::kYellow})
    if (name == StickerColourName(c)) return c;
  throw Error("unknown sticker colour '" + name + "' (expected blue, green, red or yellow)");
}

cv::Vec3b StickerNominalBgr(StickerColour colour) {
  switch (colour) {
    case StickerColour::kBlue: return {200, 90, 25};
    case StickerColour::kGreen: return {70, 175, 40};
    case StickerColour::kRed: return {45, 35, 205};
    case StickerColour::kYellow: return {35, 205, 225};
  }
  return {0, 0, 0};
}

std::vector<cv::Vec3b> SyntheticStickerSamples(StickerColour colour, int count, uint32_t seed) {
  if (count <= 0) throw Error("synthetic sticker samples: count must be positive");
  std::mt19937 rng(seed);
  const cv::Vec3b nominal = StickerNominalBgr(colour);
  // Sticker printing varies a little: +-10 per channel around the nominal colour.
  std::uniform_real_distribution<float> ink(-10.f, 10.f);
  std::vector<cv::Vec3b> out;
  out.reserve(count);
  for (int i = 0; i < count; ++i) {
    const cv::Vec3f c(nominal[0] + ink(rng), nominal[1] + ink(rng), nominal[2] + ink(rng));
    out.push_back(Lit(c, rng, 0.35f, 1.25f));
  }
  return out;
}

std::vector<cv::Vec3b> SyntheticBackgroundSamples(int count, uint32_t seed) {
  if (count <= 0) throw Error("synthetic background samples: count must be positive");
  std::mt19937 rng(seed);
  // Reflectances, BGR: skin from pale to dark (the bulk), lips, hair, eye whites/iris, backgrounds.
  const std::vector<std::pair<cv::Vec3f, float>> kinds = {
      {{170, 190, 235}, 3}, {{140, 165, 220}, 3}, {{110, 140, 200}, 3}, {{80, 110, 170}, 2},  {{55, 75, 120}, 2},
      {{40, 55, 90}, 1},    {{110, 100, 190}, 1}, {{30, 35, 45}, 1},    {{40, 60, 90}, 1},    {{210, 215, 220}, 1},
      {{90, 80, 70}, 0.5},  {{128, 128, 128}, 1}, {{235, 235, 235}, 1}, {{160, 190, 210}, 1}, {{60, 60, 60}, 1}};
  std::vector<float> weights;
  for (const auto& k : kinds) weights.push_back(k.second);
  std::discrete_distribution<int> pick(weights.begin(), weights.end());
  std::uniform_real_distribution<float> vary(-12.f, 12.f);
  std::vector<cv::Vec3b> out;
  out.reserve(count);
  for (int i = 0; i < count; ++i) {
    const cv::Vec3f& base = kinds[pick(rng)].first;
    const float v = vary(rng);
    const cv::Vec3f c(base[0] + v + vary(rng) * 0.3f, base[1] + v + vary(rng) * 0.3f, base[2] + v + vary(rng) * 0.3f);
    out.push_back(Lit(c, rng, 0.3f, 1.3f));
  }
  return out;
}

ColourPredicate TrainPresetPredicate(StickerColour colour, ColourSeparability* separability) {
  const uint32_t seed = 1000u + static_cast<uint32_t>(colour);
  ColourPredicate pred = ColourPredicate::Train(SyntheticStickerSamples(colour, 20000, seed),
                                                SyntheticBackgroundSamples(60000, seed + 77), {}, separability);
  pred.set_name(StickerColourName(colour));
  return pred;
}

}  // namespace facecap
