// The sticker colour presets (assets/colours/{blue,green,red,yellow}.json) and the synthetic
// samples they are trained from: sticker reflectances and face/background reflectances seen under
// a range of illumination gains, colour temperatures and sensor noise. Regenerate the files with
// `facecap colour-preset --colour NAME --out assets/colours/NAME.json`.
#pragma once

#include <cstdint>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "facecap/tracking/colour_predicate.h"

namespace facecap {

enum class StickerColour { kBlue, kGreen, kRed, kYellow };

const char* StickerColourName(StickerColour colour);  // "blue", ...
// Inverse of StickerColourName; throws facecap::Error for an unknown name.
StickerColour StickerColourFromName(const std::string& name);
// Nominal BGR of the sticker under white light at full exposure.
cv::Vec3b StickerNominalBgr(StickerColour colour);

// Sticker pixels under varied light (gain 0.35..1.25, tint +-8 %, noise sigma 5), deterministic.
std::vector<cv::Vec3b> SyntheticStickerSamples(StickerColour colour, int count, uint32_t seed);
// Skin (light to dark), lips, hair, eyes, grey/white/beige backgrounds under the same light.
std::vector<cv::Vec3b> SyntheticBackgroundSamples(int count, uint32_t seed);

// Trains the preset predicate for one colour from the synthetic samples.
ColourPredicate TrainPresetPredicate(StickerColour colour, ColourSeparability* separability = nullptr);

}  // namespace facecap
