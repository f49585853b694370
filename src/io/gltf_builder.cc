#include "gltf_builder.h"

#include <algorithm>
#include <sstream>

#include "facecap/core/error.h"
#include "facecap/core/mesh.h"

namespace facecap::io::gltf {

int AddView(tinygltf::Model* model, const void* data, size_t bytes, int target) {
  auto& buf = model->buffers[0].data;
  while (buf.size() % 4) buf.push_back(0);
  tinygltf::BufferView view;
  view.buffer = 0;
  view.byteOffset = buf.size();
  view.byteLength = bytes;
  if (target) view.target = target;
  const auto* p = static_cast<const unsigned char*>(data);
  buf.insert(buf.end(), p, p + bytes);
  model->bufferViews.push_back(view);
  return static_cast<int>(model->bufferViews.size()) - 1;
}

int AddAccessor(tinygltf::Model* model, int view, int component, int type, size_t count, std::vector<double> min,
                std::vector<double> max) {
  tinygltf::Accessor a;
  a.bufferView = view;
  a.byteOffset = 0;
  a.componentType = component;
  a.type = type;
  a.count = count;
  a.minValues = std::move(min);
  a.maxValues = std::move(max);
  model->accessors.push_back(a);
  return static_cast<int>(model->accessors.size()) - 1;
}

namespace {
void Bounds(const std::vector<float>& xyz, bool include_zero, std::vector<double>* mn, std::vector<double>* mx) {
  const size_t n = xyz.size() / 3;
  mn->assign(3, (n || include_zero) ? 1e300 : 0.0);
  mx->assign(3, (n || include_zero) ? -1e300 : 0.0);
  for (size_t i = 0; i < n; ++i)
    for (int k = 0; k < 3; ++k) {
      (*mn)[k] = std::min((*mn)[k], static_cast<double>(xyz[3 * i + k]));
      (*mx)[k] = std::max((*mx)[k], static_cast<double>(xyz[3 * i + k]));
    }
  if (include_zero)
    for (int k = 0; k < 3; ++k) {
      (*mn)[k] = std::min((*mn)[k], 0.0);
      (*mx)[k] = std::max((*mx)[k], 0.0);
    }
}

// A sparse VEC3 accessor of `count` elements (zero but for index_count rows given by indices_view)
// whose values view holds those rows in `component_type`.
int AddSparseVec3Accessor(tinygltf::Model* model, size_t count, int indices_view, size_t index_count, int values_view,
                          int component_type, bool normalized, const std::vector<double>& mn,
                          const std::vector<double>& mx) {
  const int a = AddAccessor(model, -1, component_type, TINYGLTF_TYPE_VEC3, count, mn, mx);
  auto& acc = model->accessors[a];
  acc.normalized = normalized;
  acc.sparse.isSparse = true;
  acc.sparse.count = static_cast<int>(index_count);
  acc.sparse.indices.bufferView = indices_view;
  acc.sparse.indices.byteOffset = 0;
  acc.sparse.indices.componentType = TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT;
  acc.sparse.values.bufferView = values_view;
  acc.sparse.values.byteOffset = 0;
  return a;
}
}  // namespace

int AddVec3(tinygltf::Model* model, const std::vector<float>& xyz, bool with_bounds, int target) {
  std::vector<double> mn, mx;
  if (with_bounds) Bounds(xyz, false, &mn, &mx);
  const int view = AddView(model, xyz.data(), xyz.size() * sizeof(float), target);
  return AddAccessor(model, view, TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_VEC3, xyz.size() / 3, mn, mx);
}

int AddSparseVec3(tinygltf::Model* model, size_t count, int indices_view, size_t index_count,
                  const std::vector<float>& xyz, bool with_bounds) {
  std::vector<double> mn, mx;
  if (with_bounds) Bounds(xyz, index_count < count, &mn, &mx);
  const int values_view = AddView(model, xyz.data(), xyz.size() * sizeof(float), 0);
  return AddSparseVec3Accessor(model, count, indices_view, index_count, values_view, TINYGLTF_COMPONENT_TYPE_FLOAT,
                               false, mn, mx);
}

int AddSparseShortVec3(tinygltf::Model* model, size_t count, int indices_view, size_t index_count,
                       const std::vector<int16_t>& xyz, bool with_bounds) {
  std::vector<double> mn, mx;
  if (with_bounds) Bounds(std::vector<float>(xyz.begin(), xyz.end()), index_count < count, &mn, &mx);
  const int values_view = AddView(model, xyz.data(), xyz.size() * sizeof(int16_t), 0);
  return AddSparseVec3Accessor(model, count, indices_view, index_count, values_view, TINYGLTF_COMPONENT_TYPE_SHORT,
                               true, mn, mx);
}

std::vector<Eigen::Vector3f> UnitVertexNormals(const std::vector<Eigen::Vector3f>& positions_mm,
                                               const std::vector<Eigen::Vector3i>& triangles) {
  std::vector<Eigen::Vector3f> n;
  ComputeVertexNormals(positions_mm, triangles, &n);
  for (auto& v : n) {
    const float len = v.norm();
    v = (len > 1e-12f && std::isfinite(len)) ? Eigen::Vector3f(v / len) : Eigen::Vector3f::UnitZ();
  }
  return n;
}

void AddSingleNodeScene(tinygltf::Model* model, const std::string& name) {
  tinygltf::Node node;
  node.name = name;
  node.mesh = 0;
  model->nodes.push_back(node);
  tinygltf::Scene scene;
  scene.name = "facecap";
  scene.nodes.push_back(static_cast<int>(model->nodes.size()) - 1);
  model->scenes.push_back(scene);
  model->defaultScene = 0;
}

int AddKeyTimes(tinygltf::Model* model, const std::vector<double>& times_s) {
  std::vector<float> times(times_s.size());
  for (size_t k = 0; k < times.size(); ++k) {
    times[k] = static_cast<float>(times_s[k] - times_s.front());
    if (k > 0 && !(times[k] > times[k - 1])) times[k] = std::nextafter(times[k - 1], 1e30f);
  }
  const int view = AddView(model, times.data(), times.size() * sizeof(float), 0);
  return AddAccessor(model, view, TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_SCALAR, times.size(), {times.front()},
                     {times.back()});
}

void AddWeightsChannel(tinygltf::Model* model, tinygltf::Animation* animation, int node, int input_accessor,
                       const std::vector<float>& weights) {
  const int view = AddView(model, weights.data(), weights.size() * sizeof(float), 0);
  tinygltf::AnimationSampler sampler;
  sampler.input = input_accessor;
  sampler.output = AddAccessor(model, view, TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_SCALAR, weights.size());
  sampler.interpolation = "LINEAR";
  animation->samplers.push_back(sampler);
  tinygltf::AnimationChannel channel;
  channel.sampler = static_cast<int>(animation->samplers.size()) - 1;
  channel.target_node = node;
  channel.target_path = "weights";
  animation->channels.push_back(channel);
}

void AddNodeTrsChannels(tinygltf::Model* model, tinygltf::Animation* animation, int node, int input_accessor,
                        const std::vector<Eigen::Quaternionf>& rotations,
                        const std::vector<Eigen::Vector3f>& translations, float scale) {
  if (!rotations.empty()) {
    std::vector<float> q;
    q.reserve(4 * rotations.size());
    for (const auto& r : rotations) {
      const Eigen::Quaterniond u = r.cast<double>().normalized();
      for (double c : {u.x(), u.y(), u.z(), u.w()}) q.push_back(static_cast<float>(c));
    }
    const int view = AddView(model, q.data(), q.size() * sizeof(float), 0);
    const int acc = AddAccessor(model, view, TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_VEC4, rotations.size());
    tinygltf::AnimationSampler s;
    s.input = input_accessor;
    s.output = acc;
    s.interpolation = "LINEAR";  // glTF players slerp rotations
    animation->samplers.push_back(s);
    tinygltf::AnimationChannel c;
    c.sampler = static_cast<int>(animation->samplers.size()) - 1;
    c.target_node = node;
    c.target_path = "rotation";
    animation->channels.push_back(c);
  }
  if (!translations.empty()) {
    std::vector<float> t;
    t.reserve(3 * translations.size());
    for (const auto& v : translations)
      for (int k = 0; k < 3; ++k) t.push_back(scale * v(k));
    const int view = AddView(model, t.data(), t.size() * sizeof(float), 0);
    const int acc = AddAccessor(model, view, TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_VEC3, translations.size());
    tinygltf::AnimationSampler s;
    s.input = input_accessor;
    s.output = acc;
    s.interpolation = "LINEAR";
    animation->samplers.push_back(s);
    tinygltf::AnimationChannel c;
    c.sampler = static_cast<int>(animation->samplers.size()) - 1;
    c.target_node = node;
    c.target_path = "translation";
    animation->channels.push_back(c);
  }
}

std::string ToGlbBytes(tinygltf::Model* model, const std::string& path) {
  model->buffers[0].data.resize((model->buffers[0].data.size() + 3) / 4 * 4, 0);
  std::ostringstream stream(std::ios::binary);
  tinygltf::TinyGLTF writer;
  if (!writer.WriteGltfSceneToStream(model, stream, false, true))
    throw Error(path + ": tinygltf could not serialise the model");
  return stream.str();
}

}  // namespace facecap::io::gltf
