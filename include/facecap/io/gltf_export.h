// The animated face as glTF 2.0 binary (.glb) that Blender, three.js and other players import
// and play. Design (docs/perform.md): one morph target per keyframe holding that frame's baked
// vertex offsets from the rest mesh, and one "weights" animation channel whose LINEAR sampler is
// one-hot at each key time. A player then shows exactly facecap's deformation at every key and a
// linear blend of neighbouring keys in between (muscle deformation is non-linear in the
// contractions, so per-muscle morph targets with animated weights could not reproduce it).
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

namespace facecap::io {

// A mesh and its vertex positions over time (mm, mesh frame: +Y up, +Z out of the face).
struct MeshAnimation {
  std::string name = "face";
  std::vector<Eigen::Vector3f> rest_positions_mm;
  std::vector<Eigen::Vector3i> triangles;
  std::vector<double> times_s;                             // increasing, one per frame
  std::vector<std::vector<Eigen::Vector3f>> frames_mm;     // positions per frame, same count as rest
};

// Options for ExportAnimatedGlb.
struct GltfExportOptions {
  int max_keyframes = 0;        // 0 = every frame is a key; otherwise evenly spaced frames
                                // (first and last kept), bounding the file size for long takes
  bool write_normals = true;    // rest normals and per-key normal offsets (smooth shading)
  double units_per_mm = 0.001;  // glTF is in metres; 1.0 keeps millimetres
  bool IsValid(std::string* error) const;
};

// What an export wrote.
struct GltfExportReport {
  int keyframes = 0;
  int vertices = 0;
  int triangles = 0;
  size_t bytes = 0;            // file size
  double duration_s = 0.0;
};

// Writes `animation` to `path` (.glb), atomically (a temporary file, then a rename). Throws
// facecap::Error for an empty mesh, a triangle index out of range, a frame whose vertex count
// differs from the rest mesh, non-increasing or mismatched times, NaN positions, bad options, or a
// file that cannot be written.
GltfExportReport ExportAnimatedGlb(const MeshAnimation& animation, const std::string& path,
                                   const GltfExportOptions& options = {});

// A .glb read back with tinygltf: the first mesh's first primitive, its morph targets, and the
// first animation's weights channel, converted to mm. Used to verify exports and by tests.
struct GlbAnimation {
  std::vector<Eigen::Vector3f> rest_positions_mm;
  std::vector<Eigen::Vector3i> triangles;
  std::vector<std::vector<Eigen::Vector3f>> target_offsets_mm;  // one per morph target
  std::vector<std::string> target_names;
  std::vector<float> key_times_s;
  std::vector<float> key_weights;  // key_times_s.size() x target count, row-major
  std::string interpolation;       // "LINEAR" or "STEP"

  // Positions at time t as a glTF player evaluates them: weights interpolated per the sampler
  // (clamped outside the key range), then rest + sum_k w_k * offset_k.
  std::vector<Eigen::Vector3f> PositionsAt(double time_s) const;
};

// Reads a .glb written by ExportAnimatedGlb (or any with the same structure). Throws
// facecap::Error naming the file for an unreadable file, no mesh, or accessors of the wrong type.
GlbAnimation ReadAnimatedGlb(const std::string& path, double units_per_mm = 0.001);

}  // namespace facecap::io
