// Which frames of a take become keys of the exported animation, decided before the take is solved
// so that only those frames' meshes are held in memory: a long take runs in bounded memory
// (issue 15: 10 minutes, 18,000 frames, in well under 1 GB).
#pragma once

#include <vector>

namespace facecap::perform {

// Without an explicit --max-keyframes a take keeps every frame up to this many (10 s at 30 fps);
// longer takes get this many evenly spaced keys (and the command says so). The glb export holds
// ~1.9 MB per key of the 17.7k-vertex default face (positions, normals, the file's bytes), so 300
// keys stay near 600 MB whatever the take's length (issue 15: <= 1 GB for 10 minutes).
constexpr int kDefaultMaxKeyframes = 300;

// Evenly spaced frame indices in [0, frames), first and last kept; every frame when max_keys is 0
// or >= frames (the rule of io::ExportAnimatedGlb's max_keyframes, so both give the same keys).
// Throws facecap::Error for negative counts.
std::vector<int> EvenlySpacedKeyframes(int frames, int max_keys);

}  // namespace facecap::perform
