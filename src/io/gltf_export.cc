// tinygltf (Debian libtinygltf-dev) is implemented here, once for the whole program. It uses the
// system nlohmann json; images are not needed, so stb_image is left out.
#include "gltf_builder.h"  // tiny_gltf.h's declarations; the implementation follows

#define TINYGLTF_IMPLEMENTATION
#include <tiny_gltf.h>

#include "facecap/io/gltf_export.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "facecap/core/error.h"
#include "facecap/core/file_io.h"
#include "facecap/core/mesh.h"

namespace facecap::io {
namespace {

// The buffer, accessor and vec3 helpers are the glTF builder's (gltf_builder.h), shared with the
// compact and character exports.
using gltf::AddAccessor;
using gltf::AddView;
int AddVec3(tinygltf::Model* model, const std::vector<float>& xyz, bool with_bounds) {
  return gltf::AddVec3(model, xyz, with_bounds, TINYGLTF_TARGET_ARRAY_BUFFER);
}

std::vector<int> KeyframeIndices(int frames, int max_keys) {
  std::vector<int> keys;
  if (max_keys <= 0 || max_keys >= frames) {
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

void Validate(const MeshAnimation& a, const std::string& path) {
  const int nv = static_cast<int>(a.rest_positions_mm.size());
  if (nv == 0) throw Error(path + ": the mesh has no vertices");
  if (a.triangles.empty()) throw Error(path + ": the mesh has no triangles");
  for (size_t t = 0; t < a.triangles.size(); ++t)
    for (int k = 0; k < 3; ++k)
      if (a.triangles[t](k) < 0 || a.triangles[t](k) >= nv)
        throw Error(path + ": triangle " + std::to_string(t) + " refers to vertex " +
                    std::to_string(a.triangles[t](k)) + " of " + std::to_string(nv));
  for (int i = 0; i < nv; ++i)
    if (!a.rest_positions_mm[i].allFinite())
      throw Error(path + ": rest vertex " + std::to_string(i) + " is NaN or infinite");
  if (a.frames_mm.empty()) throw Error(path + ": the animation has no frames");
  if (a.frames_mm.size() != a.times_s.size())
    throw Error(path + ": " + std::to_string(a.frames_mm.size()) + " frames but " + std::to_string(a.times_s.size()) +
                " times");
  for (size_t f = 0; f < a.frames_mm.size(); ++f) {
    if (static_cast<int>(a.frames_mm[f].size()) != nv)
      throw Error(path + ": frame " + std::to_string(f) + " has " + std::to_string(a.frames_mm[f].size()) +
                  " vertices, the mesh has " + std::to_string(nv));
    if (!std::isfinite(a.times_s[f])) throw Error(path + ": time of frame " + std::to_string(f) + " is not finite");
    if (f > 0 && !(a.times_s[f] > a.times_s[f - 1]))
      throw Error(path + ": frame times must increase (frame " + std::to_string(f) + " at " +
                  std::to_string(a.times_s[f]) + " s)");
    for (int i = 0; i < nv; ++i)
      if (!a.frames_mm[f][i].allFinite())
        throw Error(path + ": frame " + std::to_string(f) + " vertex " + std::to_string(i) + " is NaN or infinite");
  }
  if (!a.head_rotations.empty() && a.head_rotations.size() != a.frames_mm.size())
    throw Error(path + ": " + std::to_string(a.head_rotations.size()) + " head rotations for " +
                std::to_string(a.frames_mm.size()) + " frames");
  if (!a.head_translations_mm.empty() && a.head_translations_mm.size() != a.frames_mm.size())
    throw Error(path + ": " + std::to_string(a.head_translations_mm.size()) + " head translations for " +
                std::to_string(a.frames_mm.size()) + " frames");
  for (size_t f = 0; f < a.head_rotations.size(); ++f)
    if (!a.head_rotations[f].coeffs().allFinite() || a.head_rotations[f].norm() < 1e-6f)
      throw Error(path + ": head rotation of frame " + std::to_string(f) + " is not a rotation");
  for (size_t f = 0; f < a.head_translations_mm.size(); ++f)
    if (!a.head_translations_mm[f].allFinite())
      throw Error(path + ": head translation of frame " + std::to_string(f) + " is NaN or infinite");
}

}  // namespace

bool GltfExportOptions::IsValid(std::string* error) const {
  if (max_keyframes < 0) {
    if (error) *error = "max_keyframes must be >= 0 (0 = every frame)";
    return false;
  }
  if (!(units_per_mm > 0) || !std::isfinite(units_per_mm)) {
    if (error) *error = "units_per_mm must be a positive number";
    return false;
  }
  return true;
}

GltfExportReport ExportAnimatedGlb(const MeshAnimation& animation, const std::string& path,
                                   const GltfExportOptions& options) {
  std::string why;
  if (!options.IsValid(&why)) throw Error(path + ": glTF export options: " + why);
  Validate(animation, path);
  const int nv = static_cast<int>(animation.rest_positions_mm.size());
  const float s = static_cast<float>(options.units_per_mm);
  const std::vector<int> keys = KeyframeIndices(static_cast<int>(animation.frames_mm.size()), options.max_keyframes);
  const int nk = static_cast<int>(keys.size());

  tinygltf::Model model;
  model.asset.version = "2.0";
  model.asset.generator = "facecap";
  model.buffers.resize(1);

  tinygltf::Primitive prim;
  prim.mode = TINYGLTF_MODE_TRIANGLES;
  {
    std::vector<float> xyz(3 * nv);
    for (int i = 0; i < nv; ++i)
      for (int k = 0; k < 3; ++k) xyz[3 * i + k] = s * animation.rest_positions_mm[i](k);
    prim.attributes["POSITION"] = AddVec3(&model, xyz, true);
  }
  std::vector<Eigen::Vector3f> rest_normals;
  if (options.write_normals) {
    rest_normals = gltf::UnitVertexNormals(animation.rest_positions_mm, animation.triangles);
    std::vector<float> xyz(3 * nv);
    for (int i = 0; i < nv; ++i)
      for (int k = 0; k < 3; ++k) xyz[3 * i + k] = rest_normals[i](k);
    prim.attributes["NORMAL"] = AddVec3(&model, xyz, false);
  }
  {
    std::vector<uint32_t> idx;
    idx.reserve(3 * animation.triangles.size());
    for (const auto& t : animation.triangles)
      for (int k = 0; k < 3; ++k) idx.push_back(static_cast<uint32_t>(t(k)));
    const int view = AddView(&model, idx.data(), idx.size() * sizeof(uint32_t), TINYGLTF_TARGET_ELEMENT_ARRAY_BUFFER);
    prim.indices = AddAccessor(&model, view, TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT, TINYGLTF_TYPE_SCALAR, idx.size(),
                               {0.0}, {static_cast<double>(nv - 1)});
  }

  // One morph target per keyframe: that frame's offsets from the rest mesh.
  tinygltf::Value::Array target_names;
  std::vector<Eigen::Vector3f> normals;
  for (int k = 0; k < nk; ++k) {
    const auto& frame = animation.frames_mm[keys[k]];
    std::vector<float> d(3 * nv);
    for (int i = 0; i < nv; ++i)
      for (int c = 0; c < 3; ++c) d[3 * i + c] = s * (frame[i](c) - animation.rest_positions_mm[i](c));
    std::map<std::string, int> target;
    target["POSITION"] = AddVec3(&model, d, true);
    if (options.write_normals) {
      normals = gltf::UnitVertexNormals(frame, animation.triangles);
      for (int i = 0; i < nv; ++i)
        for (int c = 0; c < 3; ++c) d[3 * i + c] = normals[i](c) - rest_normals[i](c);
      target["NORMAL"] = AddVec3(&model, d, false);
    }
    prim.targets.push_back(target);
    char name[32];
    std::snprintf(name, sizeof(name), "frame_%05d", keys[k]);
    target_names.emplace_back(std::string(name));
  }

  tinygltf::Mesh mesh;
  mesh.name = animation.name;
  mesh.primitives.push_back(prim);
  mesh.weights.assign(nk, 0.0);
  tinygltf::Value::Object extras;
  extras["targetNames"] = tinygltf::Value(target_names);  // shape-key names in Blender
  mesh.extras = tinygltf::Value(extras);
  model.meshes.push_back(mesh);

  gltf::AddSingleNodeScene(&model, animation.name);

  // The weights animation: at key time k the weights are one-hot on target k.
  std::vector<double> key_times_s(nk);
  for (int k = 0; k < nk; ++k) key_times_s[k] = animation.times_s[keys[k]];
  std::vector<float> weights(static_cast<size_t>(nk) * nk, 0.f);
  for (int k = 0; k < nk; ++k) weights[static_cast<size_t>(k) * nk + k] = 1.f;
  tinygltf::Animation anim;
  anim.name = animation.name + "_performance";
  const int in_acc = gltf::AddKeyTimes(&model, key_times_s);
  gltf::AddWeightsChannel(&model, &anim, 0, in_acc, weights);
  {  // the head's rigid motion at the same keys
    std::vector<Eigen::Quaternionf> rotations;
    std::vector<Eigen::Vector3f> translations;
    for (int k = 0; k < nk; ++k) {
      if (!animation.head_rotations.empty()) rotations.push_back(animation.head_rotations[keys[k]]);
      if (!animation.head_translations_mm.empty()) translations.push_back(animation.head_translations_mm[keys[k]]);
    }
    gltf::AddNodeTrsChannels(&model, &anim, 0, in_acc, rotations, translations, s);
  }
  model.animations.push_back(anim);
  const std::string bytes = gltf::ToGlbBytes(&model, path);
  WriteFileAtomically(path, bytes);

  GltfExportReport report;
  report.keyframes = nk;
  report.vertices = nv;
  report.triangles = static_cast<int>(animation.triangles.size());
  report.bytes = bytes.size();
  report.duration_s = model.accessors[in_acc].maxValues[0];
  return report;
}

namespace {

// One component as a float: float as is; an integer as its value, or, normalized, as glTF 2.0
// sec. 3.11 decodes it (signed: max(c / (2^(n-1) - 1), -1); unsigned: c / (2^n - 1)).
float DecodeComponent(const unsigned char* p, int component_type, bool normalized) {
  switch (component_type) {
    case TINYGLTF_COMPONENT_TYPE_FLOAT: {
      float x;
      std::memcpy(&x, p, 4);
      return x;
    }
    case TINYGLTF_COMPONENT_TYPE_BYTE: {
      int8_t x;
      std::memcpy(&x, p, 1);
      return normalized ? std::max(x / 127.f, -1.f) : x;
    }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: return normalized ? *p / 255.f : *p;
    case TINYGLTF_COMPONENT_TYPE_SHORT: {
      int16_t x;
      std::memcpy(&x, p, 2);
      return normalized ? std::max(x / 32767.f, -1.f) : x;
    }
    default: {  // UNSIGNED_SHORT (checked by the caller)
      uint16_t x;
      std::memcpy(&x, p, 2);
      return normalized ? x / 65535.f : x;
    }
  }
}

// Reads an accessor of scalars / vec3 / vec4 as a flat float vector (honouring byteStride): float,
// or 8/16-bit integers, normalized or not (KHR_mesh_quantization); sparse values included.
std::vector<float> ReadFloats(const tinygltf::Model& m, int accessor, int type, const std::string& what,
                              const std::string& path) {
  if (accessor < 0 || accessor >= static_cast<int>(m.accessors.size()))
    throw Error(path + ": " + what + " refers to a missing accessor");
  const auto& a = m.accessors[accessor];
  const int ct = a.componentType;
  const bool known = ct == TINYGLTF_COMPONENT_TYPE_FLOAT || ct == TINYGLTF_COMPONENT_TYPE_BYTE ||
                     ct == TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE || ct == TINYGLTF_COMPONENT_TYPE_SHORT ||
                     ct == TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT;
  if (!known || a.type != type)
    throw Error(path + ": " + what + " is not a float or 8/16-bit " +
                (type == TINYGLTF_TYPE_VEC3   ? "VEC3"
                 : type == TINYGLTF_TYPE_VEC4 ? "VEC4"
                                              : "SCALAR") +
                " accessor");
  const int comps = type == TINYGLTF_TYPE_VEC3 ? 3 : type == TINYGLTF_TYPE_VEC4 ? 4 : 1;
  const size_t csize = static_cast<size_t>(tinygltf::GetComponentSizeInBytes(static_cast<uint32_t>(ct)));
  const size_t esize = comps * csize;
  auto decode = [&](const unsigned char* p, float* out) {
    for (int c = 0; c < comps; ++c) out[c] = DecodeComponent(p + c * csize, ct, a.normalized);
  };
  std::vector<float> out(a.count * comps, 0.f);
  if (a.bufferView >= 0) {
    const auto& v = m.bufferViews.at(a.bufferView);
    const auto& b = m.buffers.at(v.buffer);
    const size_t stride = v.byteStride ? v.byteStride : esize;
    const size_t start = v.byteOffset + a.byteOffset;
    if (a.count && start + (a.count - 1) * stride + esize > b.data.size())
      throw Error(path + ": " + what + " runs past the end of its buffer");
    for (size_t i = 0; i < a.count; ++i) decode(b.data.data() + start + i * stride, &out[i * comps]);
  }
  if (a.sparse.isSparse) {  // glTF 2.0 sec. 3.6.2.3: values replace the base at the indices
    const auto& iv = m.bufferViews.at(a.sparse.indices.bufferView);
    const auto& vv = m.bufferViews.at(a.sparse.values.bufferView);
    const auto& ib = m.buffers.at(iv.buffer);
    const auto& vb = m.buffers.at(vv.buffer);
    const int isize = tinygltf::GetComponentSizeInBytes(static_cast<uint32_t>(a.sparse.indices.componentType));
    const size_t n = static_cast<size_t>(a.sparse.count);
    const size_t istart = iv.byteOffset + a.sparse.indices.byteOffset;
    const size_t vstart = vv.byteOffset + a.sparse.values.byteOffset;
    if (isize <= 0 || istart + n * isize > ib.data.size() || vstart + n * esize > vb.data.size())
      throw Error(path + ": " + what + ": sparse indices or values run past the end of their buffer");
    for (size_t k = 0; k < n; ++k) {
      uint32_t idx = 0;
      const unsigned char* p = ib.data.data() + istart + k * isize;
      if (isize == 1)
        idx = *p;
      else if (isize == 2) {
        uint16_t x;
        std::memcpy(&x, p, 2);
        idx = x;
      } else
        std::memcpy(&idx, p, 4);
      if (idx >= a.count) throw Error(path + ": " + what + ": sparse index " + std::to_string(idx) + " out of range");
      decode(vb.data.data() + vstart + k * esize, &out[idx * comps]);
    }
  }
  return out;
}

std::vector<uint32_t> ReadIndices(const tinygltf::Model& m, int accessor, const std::string& path) {
  const auto& a = m.accessors.at(accessor);
  const auto& v = m.bufferViews.at(a.bufferView);
  const auto& b = m.buffers.at(v.buffer);
  const int size = tinygltf::GetComponentSizeInBytes(static_cast<uint32_t>(a.componentType));
  if (size <= 0 || a.type != TINYGLTF_TYPE_SCALAR) throw Error(path + ": indices accessor has a bad type");
  const size_t stride = v.byteStride ? v.byteStride : size;
  const size_t start = v.byteOffset + a.byteOffset;
  if (a.count && start + (a.count - 1) * stride + size > b.data.size())
    throw Error(path + ": indices run past the end of their buffer");
  std::vector<uint32_t> out(a.count);
  for (size_t i = 0; i < a.count; ++i) {
    const unsigned char* p = b.data.data() + start + i * stride;
    if (size == 1)
      out[i] = *p;
    else if (size == 2) {
      uint16_t x;
      std::memcpy(&x, p, 2);
      out[i] = x;
    } else {
      uint32_t x;
      std::memcpy(&x, p, 4);
      out[i] = x;
    }
  }
  return out;
}

std::vector<Eigen::Vector3f> ToPoints(const std::vector<float>& xyz, float mm_per_unit) {
  std::vector<Eigen::Vector3f> p(xyz.size() / 3);
  for (size_t i = 0; i < p.size(); ++i)
    p[i] = mm_per_unit * Eigen::Vector3f(xyz[3 * i], xyz[3 * i + 1], xyz[3 * i + 2]);
  return p;
}

}  // namespace

GlbAnimation ReadAnimatedGlb(const std::string& path, double units_per_mm) {
  tinygltf::TinyGLTF loader;
  tinygltf::Model m;
  std::string err, warn;
  if (!std::filesystem::exists(path)) throw Error(path + ": no such file");
  if (!loader.LoadBinaryFromFile(&m, &err, &warn, path))
    throw Error(path + ": not a readable glTF binary (" + err + ")");
  if (m.meshes.empty() || m.meshes[0].primitives.empty()) throw Error(path + ": the file has no mesh");
  const auto& prim = m.meshes[0].primitives[0];
  const float mm = static_cast<float>(1.0 / units_per_mm);
  GlbAnimation g;
  if (!prim.attributes.count("POSITION")) throw Error(path + ": the mesh has no POSITION attribute");
  g.rest_positions_mm =
      ToPoints(ReadFloats(m, prim.attributes.at("POSITION"), TINYGLTF_TYPE_VEC3, "POSITION", path), mm);
  if (prim.indices >= 0) {
    const auto idx = ReadIndices(m, prim.indices, path);
    for (size_t t = 0; t + 2 < idx.size(); t += 3) g.triangles.emplace_back(idx[t], idx[t + 1], idx[t + 2]);
  }
  for (size_t k = 0; k < prim.targets.size(); ++k) {
    if (!prim.targets[k].count("POSITION"))
      throw Error(path + ": morph target " + std::to_string(k) + " has no POSITION");
    g.target_offsets_mm.push_back(
        ToPoints(ReadFloats(m, prim.targets[k].at("POSITION"), TINYGLTF_TYPE_VEC3, "morph target POSITION", path), mm));
    if (g.target_offsets_mm.back().size() != g.rest_positions_mm.size())
      throw Error(path + ": morph target " + std::to_string(k) + " has the wrong vertex count");
  }
  for (double w : m.meshes[0].weights) g.default_weights.push_back(static_cast<float>(w));
  const auto& ex = m.meshes[0].extras;
  if (ex.IsObject() && ex.Has("targetNames") && ex.Get("targetNames").IsArray())
    for (size_t k = 0; k < ex.Get("targetNames").ArrayLen(); ++k)
      g.target_names.push_back(ex.Get("targetNames").Get(static_cast<int>(k)).Get<std::string>());
  int mesh_node = -1;
  for (size_t n = 0; n < m.nodes.size(); ++n)
    if (m.nodes[n].mesh == 0) {
      mesh_node = static_cast<int>(n);
      break;
    }
  for (const auto& anim : m.animations)
    for (const auto& ch : anim.channels) {
      if (ch.target_node != mesh_node || (ch.target_path != "rotation" && ch.target_path != "translation")) continue;
      const auto& sm = anim.samplers.at(ch.sampler);
      g.node_key_times_s = ReadFloats(m, sm.input, TINYGLTF_TYPE_SCALAR, "node animation input", path);
      if (ch.target_path == "rotation") {
        const auto q = ReadFloats(m, sm.output, TINYGLTF_TYPE_VEC4, "node rotation", path);
        for (size_t k = 0; k + 3 < q.size(); k += 4) g.node_rotations.emplace_back(q[k + 3], q[k], q[k + 1], q[k + 2]);
      } else {
        g.node_translations_mm = ToPoints(ReadFloats(m, sm.output, TINYGLTF_TYPE_VEC3, "node translation", path), mm);
      }
    }
  for (const auto& anim : m.animations) {
    for (const auto& ch : anim.channels) {
      if (ch.target_path != "weights") continue;
      const auto& sm = anim.samplers.at(ch.sampler);
      g.interpolation = sm.interpolation;
      if (sm.interpolation != "LINEAR" && sm.interpolation != "STEP")
        throw Error(path + ": weights sampler interpolation '" + sm.interpolation + "' is not supported");
      g.key_times_s = ReadFloats(m, sm.input, TINYGLTF_TYPE_SCALAR, "animation input", path);
      g.key_weights = ReadFloats(m, sm.output, TINYGLTF_TYPE_SCALAR, "animation output", path);
      if (g.key_weights.size() != g.key_times_s.size() * g.target_offsets_mm.size())
        throw Error(path + ": the weights animation has " + std::to_string(g.key_weights.size()) + " values for " +
                    std::to_string(g.key_times_s.size()) + " keys x " + std::to_string(g.target_offsets_mm.size()) +
                    " targets");
      return g;
    }
  }
  return g;  // a mesh without a weights animation: PositionsAt returns the rest mesh
}

namespace {
// The key interval and blend factor for t, clamped to the keys (times compared in float, as stored).
void KeyInterval(const std::vector<float>& times, double time_s, size_t* k0, size_t* k1, float* a) {
  const float t = static_cast<float>(time_s);
  *k0 = *k1 = 0;
  *a = 0.f;
  if (times.empty() || t <= times.front()) return;
  if (t >= times.back()) {
    *k0 = *k1 = times.size() - 1;
    return;
  }
  *k1 = std::upper_bound(times.begin(), times.end(), t) - times.begin();
  *k0 = *k1 - 1;
  *a = (t - times[*k0]) / (times[*k1] - times[*k0]);
}
}  // namespace

Eigen::Quaternionf GlbAnimation::NodeRotationAt(double time_s) const {
  if (node_rotations.empty() || node_rotations.size() != node_key_times_s.size()) return Eigen::Quaternionf::Identity();
  size_t k0, k1;
  float a;
  KeyInterval(node_key_times_s, time_s, &k0, &k1, &a);
  return node_rotations[k0].slerp(a, node_rotations[k1]).normalized();
}

Eigen::Vector3f GlbAnimation::NodeTranslationAt(double time_s) const {
  if (node_translations_mm.empty() || node_translations_mm.size() != node_key_times_s.size())
    return Eigen::Vector3f::Zero();
  size_t k0, k1;
  float a;
  KeyInterval(node_key_times_s, time_s, &k0, &k1, &a);
  return (1.f - a) * node_translations_mm[k0] + a * node_translations_mm[k1];
}

std::vector<Eigen::Vector3f> GlbAnimation::PositionsAt(double time_s) const {
  std::vector<Eigen::Vector3f> p = rest_positions_mm;
  const size_t nt = target_offsets_mm.size();
  if (key_times_s.empty() || nt == 0) return p;
  // Interval and blend factor, clamped to the key range.
  // Key times are stored as float (glTF): compare in float too, or a time just below the last key
  // in double would find no key after it.
  const float t_s = static_cast<float>(time_s);
  size_t k0 = 0, k1 = 0;
  float a = 0.f;
  if (t_s <= key_times_s.front()) {
    k0 = k1 = 0;
  } else if (t_s >= key_times_s.back()) {
    k0 = k1 = key_times_s.size() - 1;
  } else {
    k1 = std::upper_bound(key_times_s.begin(), key_times_s.end(), t_s) - key_times_s.begin();
    k0 = k1 - 1;
    a = (t_s - key_times_s[k0]) / (key_times_s[k1] - key_times_s[k0]);
    if (interpolation == "STEP") a = 0.f;
  }
  for (size_t t = 0; t < nt; ++t) {
    const float w = (1.f - a) * key_weights[k0 * nt + t] + a * key_weights[k1 * nt + t];
    if (w == 0.f) continue;
    for (size_t i = 0; i < p.size(); ++i) p[i] += w * target_offsets_mm[t][i];
  }
  return p;
}

}  // namespace facecap::io
