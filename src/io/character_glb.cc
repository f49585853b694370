#include "facecap/io/character_glb.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <sstream>

#include "facecap/core/error.h"
#include "facecap/core/file_io.h"
#include "facecap/core/mesh_io.h"
#include "gltf_builder.h"

namespace facecap::io {

bool IsCharacterGlbPath(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  return ext == ".glb";
}

perform::Character LoadCharacterGlb(const std::string& path, double units_per_mm) {
  const GlbAnimation g = ReadAnimatedGlb(path, units_per_mm);
  perform::Character c;
  c.name = std::filesystem::path(path).stem().string();
  c.neutral.positions_mm = g.rest_positions_mm;
  c.neutral.triangles = g.triangles;
  if (c.neutral.triangles.empty()) throw Error(path + ": the character's mesh has no triangles");
  if (g.target_offsets_mm.empty())
    throw Error(path + ": the character's mesh has no morph targets (blendshapes / shape keys) to drive");
  if (g.target_names.empty())
    throw Error(path + ": the morph targets have no names (mesh.extras.targetNames, as Blender writes them)");
  c.target_names = g.target_names;
  c.target_offsets_mm = g.target_offsets_mm;
  c.Check(path);
  return c;
}

perform::Character LoadCharacterObjs(const std::string& neutral_obj, const std::vector<std::string>& shape_objs) {
  if (shape_objs.empty()) throw Error(neutral_obj + ": no shape OBJs were given for the character");
  MeshLoadReport report;
  perform::Character c;
  c.name = std::filesystem::path(neutral_obj).stem().string();
  c.neutral = LoadMesh(neutral_obj, {}, &report);
  MeshLoadOptions same_units;
  same_units.units = report.units_detected;
  for (const auto& shape_path : shape_objs) {
    const Mesh shape = LoadMesh(shape_path, same_units);
    if (shape.positions_mm.size() != c.neutral.positions_mm.size())
      throw Error(shape_path + ": " + std::to_string(shape.positions_mm.size()) + " vertices, the neutral " +
                  neutral_obj + " has " + std::to_string(c.neutral.positions_mm.size()));
    std::vector<Eigen::Vector3f> d(shape.positions_mm.size());
    for (size_t i = 0; i < d.size(); ++i) d[i] = shape.positions_mm[i] - c.neutral.positions_mm[i];
    c.target_names.push_back(std::filesystem::path(shape_path).stem().string());
    c.target_offsets_mm.push_back(std::move(d));
  }
  c.Check(neutral_obj);
  return c;
}

std::vector<std::string> ListShapeObjs(const std::string& files_or_folder) {
  std::vector<std::string> out;
  if (std::filesystem::is_directory(files_or_folder)) {
    for (const auto& e : std::filesystem::directory_iterator(files_or_folder)) {
      std::string ext = e.path().extension().string();
      std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
      if (e.is_regular_file() && ext == ".obj") out.push_back(e.path().string());
    }
    std::sort(out.begin(), out.end());
    if (out.empty()) throw Error(files_or_folder + ": the folder holds no .obj shapes");
    return out;
  }
  std::stringstream in(files_or_folder);
  std::string item;
  while (std::getline(in, item, ','))
    if (!item.empty()) out.push_back(item);
  if (out.empty()) throw Error("--shapes: no shape OBJs given");
  return out;
}

GltfExportReport ExportCharacterGlb(const perform::Character& c, const CharacterAnimation& a, const std::string& path,
                                    double units_per_mm) {
  c.Check(path);
  const int nv = static_cast<int>(c.neutral.positions_mm.size());
  const int nk = static_cast<int>(c.target_names.size());
  const int nf = static_cast<int>(a.times_s.size());
  if (nf == 0) throw Error(path + ": the animation has no frames");
  if (static_cast<int>(a.weights.size()) != nf)
    throw Error(path + ": " + std::to_string(a.weights.size()) + " weight rows for " + std::to_string(nf) + " frames");
  if ((!a.head_rotations.empty() && static_cast<int>(a.head_rotations.size()) != nf) ||
      (!a.head_translations_mm.empty() && static_cast<int>(a.head_translations_mm.size()) != nf))
    throw Error(path + ": the head pose must be given for every frame or none");
  for (int f = 0; f < nf; ++f) {
    if (!std::isfinite(a.times_s[f]) || (f > 0 && !(a.times_s[f] > a.times_s[f - 1])))
      throw Error(path + ": frame times must be finite and increase (frame " + std::to_string(f) + ")");
    if (static_cast<int>(a.weights[f].size()) != nk)
      throw Error(path + ": frame " + std::to_string(f) + " has " + std::to_string(a.weights[f].size()) +
                  " weights for " + std::to_string(nk) + " targets");
    for (double w : a.weights[f])
      if (!std::isfinite(w)) throw Error(path + ": frame " + std::to_string(f) + " has a NaN weight");
  }
  for (const auto& t : c.neutral.triangles)
    for (int k = 0; k < 3; ++k)
      if (t(k) < 0 || t(k) >= nv) throw Error(path + ": a triangle refers to vertex " + std::to_string(t(k)));
  const float u = static_cast<float>(units_per_mm);
  tinygltf::Model model;
  model.asset.version = "2.0";
  model.asset.generator = "facecap (character blendshapes)";
  model.buffers.resize(1);
  tinygltf::Primitive prim;
  prim.mode = TINYGLTF_MODE_TRIANGLES;
  std::vector<float> xyz(3 * nv);
  for (int i = 0; i < nv; ++i)
    for (int k = 0; k < 3; ++k) xyz[3 * i + k] = u * c.neutral.positions_mm[i](k);
  prim.attributes["POSITION"] = gltf::AddVec3(&model, xyz, true, TINYGLTF_TARGET_ARRAY_BUFFER);
  const auto normals = gltf::UnitVertexNormals(c.neutral.positions_mm, c.neutral.triangles);
  for (int i = 0; i < nv; ++i)
    for (int k = 0; k < 3; ++k) xyz[3 * i + k] = normals[i](k);
  prim.attributes["NORMAL"] = gltf::AddVec3(&model, xyz, false, TINYGLTF_TARGET_ARRAY_BUFFER);
  std::vector<uint32_t> idx;
  for (const auto& t : c.neutral.triangles)
    for (int k = 0; k < 3; ++k) idx.push_back(static_cast<uint32_t>(t(k)));
  const int iv = gltf::AddView(&model, idx.data(), idx.size() * 4, TINYGLTF_TARGET_ELEMENT_ARRAY_BUFFER);
  prim.indices = gltf::AddAccessor(&model, iv, TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT, TINYGLTF_TYPE_SCALAR, idx.size(),
                                   {0.0}, {static_cast<double>(nv - 1)});
  tinygltf::Value::Array names;
  for (int k = 0; k < nk; ++k) {
    // Sparse where most vertices stay still (a face shape on a whole head).
    std::vector<uint32_t> moving;
    for (int i = 0; i < nv; ++i)
      if (c.target_offsets_mm[k][i].cwiseAbs().maxCoeff() > 0.f) moving.push_back(static_cast<uint32_t>(i));
    std::map<std::string, int> target;
    if (moving.size() * 3 < static_cast<size_t>(nv) * 2 && !moving.empty()) {
      std::vector<float> v(3 * moving.size());
      for (size_t j = 0; j < moving.size(); ++j)
        for (int d = 0; d < 3; ++d) v[3 * j + d] = u * c.target_offsets_mm[k][moving[j]](d);
      const int view = gltf::AddView(&model, moving.data(), moving.size() * 4, 0);
      target["POSITION"] = gltf::AddSparseVec3(&model, nv, view, moving.size(), v, true);
    } else {
      for (int i = 0; i < nv; ++i)
        for (int d = 0; d < 3; ++d) xyz[3 * i + d] = u * c.target_offsets_mm[k][i](d);
      target["POSITION"] = gltf::AddVec3(&model, xyz, true, TINYGLTF_TARGET_ARRAY_BUFFER);
    }
    prim.targets.push_back(target);
    names.emplace_back(c.target_names[k]);
  }
  tinygltf::Mesh mesh;
  mesh.name = c.name;
  mesh.primitives.push_back(prim);
  mesh.weights.assign(nk, 0.0);
  tinygltf::Value::Object extras;
  extras["targetNames"] = tinygltf::Value(names);
  mesh.extras = tinygltf::Value(extras);
  model.meshes.push_back(mesh);
  gltf::AddSingleNodeScene(&model, c.name);
  std::vector<float> w(static_cast<size_t>(nf) * nk);
  for (int f = 0; f < nf; ++f)
    for (int k = 0; k < nk; ++k) w[static_cast<size_t>(f) * nk + k] = static_cast<float>(a.weights[f][k]);
  tinygltf::Animation anim;
  anim.name = c.name + "_performance";
  const int in_acc = gltf::AddKeyTimes(&model, a.times_s);
  gltf::AddWeightsChannel(&model, &anim, 0, in_acc, w);
  gltf::AddNodeTrsChannels(&model, &anim, 0, in_acc, a.head_rotations, a.head_translations_mm, u);
  model.animations.push_back(anim);
  const std::string bytes = gltf::ToGlbBytes(&model, path);
  WriteFileAtomically(path, bytes);
  GltfExportReport r;
  r.keyframes = nf;
  r.vertices = nv;
  r.triangles = static_cast<int>(c.neutral.triangles.size());
  r.bytes = bytes.size();
  r.duration_s = model.accessors[in_acc].maxValues[0];
  return r;
}

}  // namespace facecap::io
