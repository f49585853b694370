// Internal: appending buffer views and accessors to a tinygltf model (one binary buffer), shared by
// the glTF writers of io/. Not a public header.
#pragma once

// The same configuration in every file that includes tiny_gltf.h (gltf_export.cc implements it).
#ifndef TINYGLTF_NO_STB_IMAGE
#define TINYGLTF_NO_STB_IMAGE
#endif
#ifndef TINYGLTF_NO_STB_IMAGE_WRITE
#define TINYGLTF_NO_STB_IMAGE_WRITE
#endif
#ifndef TINYGLTF_NO_EXTERNAL_IMAGE
#define TINYGLTF_NO_EXTERNAL_IMAGE
#endif
#include <tiny_gltf.h>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <string>
#include <vector>

namespace facecap::io::gltf {

// Appends raw bytes as a new bufferView (4-byte aligned); target 0 = none. Returns its index.
int AddView(tinygltf::Model* model, const void* data, size_t bytes, int target);
int AddAccessor(tinygltf::Model* model, int view, int component, int type, size_t count, std::vector<double> min = {},
                std::vector<double> max = {});
// A float VEC3 accessor over xyz (3 per element); bounds when asked (POSITION needs them).
int AddVec3(tinygltf::Model* model, const std::vector<float>& xyz, bool with_bounds, int target);
// A sparse float VEC3 accessor of `count` elements, zero except at `indices_view`'s indices
// (shared), whose values are xyz (3 per index). Bounds over the whole accessor (zeros included).
int AddSparseVec3(tinygltf::Model* model, size_t count, int indices_view, size_t index_count,
                  const std::vector<float>& xyz, bool with_bounds);
// The same with normalized SHORT values (KHR_mesh_quantization: a value q decodes to q / 32767;
// q in [-32767, 32767]). Bounds (integers, as the accessor stores them) when asked.
int AddSparseShortVec3(tinygltf::Model* model, size_t count, int indices_view, size_t index_count,
                       const std::vector<int16_t>& xyz, bool with_bounds);
// Unit normals for the mesh (a vertex in no triangle gets +Z, as the validator wants unit length).
std::vector<Eigen::Vector3f> UnitVertexNormals(const std::vector<Eigen::Vector3f>& positions_mm,
                                               const std::vector<Eigen::Vector3i>& triangles);
// One node showing mesh 0, named `name`, as the default scene ("facecap").
void AddSingleNodeScene(tinygltf::Model* model, const std::string& name);
// The animation keys' times in seconds from the first key as a float accessor (an animation
// sampler's input); float rounding never makes two keys equal. Returns its index.
int AddKeyTimes(tinygltf::Model* model, const std::vector<double>& times_s);
// A LINEAR morph-weights channel for `node`: `weights` holds each key's target weights in a row.
void AddWeightsChannel(tinygltf::Model* model, tinygltf::Animation* animation, int node, int input_accessor,
                       const std::vector<float>& weights);
// Adds rotation and translation channels for `node` to `animation` from per-key poses (the
// sampler input accessor is shared with the weights). Quaternions are normalised.
void AddNodeTrsChannels(tinygltf::Model* model, tinygltf::Animation* animation, int node, int input_accessor,
                        const std::vector<Eigen::Quaternionf>& rotations,
                        const std::vector<Eigen::Vector3f>& translations, float scale);
// Serialises to .glb bytes; throws facecap::Error naming `path` on failure.
std::string ToGlbBytes(tinygltf::Model* model, const std::string& path);

}  // namespace facecap::io::gltf
