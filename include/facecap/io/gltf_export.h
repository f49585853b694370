// The animated face as glTF 2.0 binary (.glb) that Blender, three.js and other players import
// and play. Design (docs/perform.md): one morph target per keyframe holding that frame's baked
// vertex offsets from the rest mesh, and one "weights" animation channel whose LINEAR sampler is
// one-hot at each key time. A player then shows exactly facecap's deformation at every key and a
// linear blend of neighbouring keys in between (muscle deformation is non-linear in the
// contractions, so per-muscle morph targets with animated weights could not reproduce it).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdio>
#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace facecap::io {

// A mesh and its vertex positions over time (mm, mesh frame: +Y up, +Z out of the face).
struct MeshAnimation {
  std::string name = "face";
  std::vector<Eigen::Vector3f> rest_positions_mm;
  std::vector<Eigen::Vector3i> triangles;
  std::vector<double> times_s;                          // increasing, one per frame
  std::vector<std::vector<Eigen::Vector3f>> frames_mm;  // positions per frame, same count as rest
  // The head's rigid motion (perform/head_motion.h: world_from_mesh, translation relative to the
  // first frame), animated on the mesh's node: empty, or one per frame.
  std::vector<Eigen::Quaternionf> head_rotations;
  std::vector<Eigen::Vector3f> head_translations_mm;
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
  size_t bytes = 0;  // file size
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
  std::vector<float> default_weights;  // mesh.weights (what a player shows without the animation)
  std::vector<float> key_times_s;
  std::vector<float> key_weights;  // key_times_s.size() x target count, row-major
  std::string interpolation;       // "LINEAR" or "STEP"
  // The mesh node's rotation / translation animation (empty when the file has none).
  std::vector<float> node_key_times_s;
  std::vector<Eigen::Quaternionf> node_rotations;
  std::vector<Eigen::Vector3f> node_translations_mm;

  // Positions at time t as a glTF player evaluates them: weights interpolated per the sampler
  // (clamped outside the key range), then rest + sum_k w_k * offset_k.
  std::vector<Eigen::Vector3f> PositionsAt(double time_s) const;
  // The node's transform at time t (slerp / lerp between keys, clamped); identity without one.
  Eigen::Quaternionf NodeRotationAt(double time_s) const;
  Eigen::Vector3f NodeTranslationAt(double time_s) const;  // mm
};

// Reads a .glb written by ExportAnimatedGlb or CompactGlbWriter (or any with the same structure;
// sparse accessors included). Throws facecap::Error naming the file for an unreadable file, no
// mesh, or accessors of the wrong type.
GlbAnimation ReadAnimatedGlb(const std::string& path, double units_per_mm = 0.001);

// Options for the compact export.
struct CompactGlbOptions {
  double tolerance_mm = 0.05;  // every vertex of every frame stays within this of the input
  int subsample_frames = 160;  // frames the first basis is computed from (principal components)
  int max_components = 400;    // the basis never grows beyond this (then the error is reported)
  bool write_normals = true;   // rest normals (unit length); without them viewers shade flat
  // Per-component normal offsets (least squares over the frames, float: ~60 % of the file, 24 MB a
  // minute of a tracked take with the corrective layer). Off, a viewer that uses the file's normals
  // shades the moving face with the rest normals; Blender recomputes them and loses nothing.
  bool write_normal_targets = false;
  // Morph target positions as normalized SHORT (KHR_mesh_quantization, a scale per target carried
  // by its weight), when every frame, as written, is still within tolerance_mm; else float.
  bool quantize_targets = true;
  double units_per_mm = 0.001;
  bool IsValid(std::string* error) const;
};

struct CompactGlbReport {
  int frames = 0;
  int components = 0;        // morph targets written, one per component (weights in [0, 1] x scale)
  int components_grown = 0;  // added while verifying frames outside the subsample
  int moving_vertices = 0;   // vertices that move at all (the sparse targets' entries)
  int vertices = 0;
  double max_error_mm = 0;  // worst vertex of any frame, reconstruction vs input (the stored values)
  bool quantized = false;   // targets written as normalized SHORT (KHR_mesh_quantization)
  size_t bytes = 0;
  double duration_s = 0;
  size_t temp_bytes = 0;  // the temporary frame file at its largest (0 when frames were regenerated)
};

// The muscle-mode performance as a compact .glb: a deformation basis of the take (the principal
// components of its frames' offsets from the rest mesh, Pearson 1901 / an SVD of the subsample's
// Gram matrix) as sparse morph targets, with one animated weights channel (LINEAR) and the head
// motion on the node. Frames are streamed: AddFrame spills each frame's offsets to a temporary
// file beside `path`, so memory holds the subsample and the basis, never the whole take. Finish
// computes the basis from `subsample_frames` frames spread over the take, then reads every frame
// back, projects it, and adds its residual as a new component wherever a vertex would be off by
// more than the tolerance, so every vertex of every frame ends within tolerance_mm. Each component
// is one target whose weights stay in [0, 1] (its weight range folded into the base, the mesh's
// default weights giving the rest face), stored as normalized SHORT (KHR_mesh_quantization) when
// every frame rebuilt from the stored values is still within tolerance_mm (else float).
class CompactGlbWriter {
 public:
  // Throws facecap::Error for an empty mesh, a bad triangle, bad options, or a temporary file that
  // cannot be created.
  CompactGlbWriter(std::string path, std::string name, std::vector<Eigen::Vector3f> rest_positions_mm,
                   std::vector<Eigen::Vector3i> triangles, CompactGlbOptions options = {});
  ~CompactGlbWriter();  // removes the temporary file
  CompactGlbWriter(const CompactGlbWriter&) = delete;
  CompactGlbWriter& operator=(const CompactGlbWriter&) = delete;

  // One frame: its time (increasing), vertex positions (mm) and, optionally, the head pose (give it
  // for every frame or for none). Throws facecap::Error for a wrong vertex count, NaN, a time
  // that does not increase, or a failed write.
  void AddFrame(double time_s, const std::vector<Eigen::Vector3f>& positions_mm,
                const Eigen::Quaternionf* head_rotation = nullptr,
                const Eigen::Vector3f* head_translation_mm = nullptr);
  int frame_count() const { return frames_; }
  // Regenerates frame f's positions (exactly as they were given to AddFrame) when Finish reads the
  // frames back, instead of spilling every frame to the temporary file: e.g. the geometric face
  // deformed again from the frame's DOFs (issue 13: 12 bytes per vertex per frame on disk, 3.8 GB
  // for a 10-minute take of the default face, become nothing). Set before the first AddFrame;
  // throws facecap::Error after it. Finish calls it up to three times per frame.
  using FrameSource = std::function<void(int frame, std::vector<Eigen::Vector3f>* positions_mm)>;
  void RegenerateFramesWith(FrameSource source);
  // Writes the .glb atomically and returns what it wrote. Throws facecap::Error for no frames or an
  // unwritable file. Call once.
  CompactGlbReport Finish();

 private:
  std::string path_, name_, temp_path_;
  std::vector<Eigen::Vector3f> rest_;
  std::vector<Eigen::Vector3i> triangles_;
  CompactGlbOptions options_;
  std::FILE* temp_ = nullptr;
  FrameSource source_;
  size_t temp_bytes_ = 0;
  int frames_ = 0;
  std::vector<double> times_s_;
  std::vector<float> max_offset_mm_;  // per vertex, over the frames so far
  std::vector<Eigen::Quaternionf> head_rotations_;
  std::vector<Eigen::Vector3f> head_translations_mm_;
  bool finished_ = false;
};

// Convenience: the compact export of a whole MeshAnimation (frames streamed through the writer).
CompactGlbReport ExportCompactGlb(const MeshAnimation& animation, const std::string& path,
                                  const CompactGlbOptions& options = {});

}  // namespace facecap::io
