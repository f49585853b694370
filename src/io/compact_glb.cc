// The compact muscle-mode .glb (gltf_export.h, CompactGlbWriter): principal components of the
// take's offsets from the rest mesh, grown until every frame is within tolerance; one quantized
// target per component, weights in [0, 1] (issue 13, session 5).
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <random>

#include "facecap/core/error.h"
#include "facecap/core/file_io.h"
#include "facecap/io/gltf_export.h"
#include "gltf_builder.h"

namespace facecap::io {
namespace {

// Largest vertex error of offsets d (3 per vertex, moving vertices only) against their
// reconstruction B w.
double MaxVertexError(const Eigen::VectorXd& residual) {
  double worst = 0;
  for (Eigen::Index i = 0; i + 2 < residual.size(); i += 3) worst = std::max(worst, residual.segment<3>(i).norm());
  return worst;
}

}  // namespace

bool CompactGlbOptions::IsValid(std::string* error) const {
  auto fail = [&](const char* why) {
    if (error) *error = why;
    return false;
  };
  if (!(tolerance_mm > 0) || !std::isfinite(tolerance_mm)) return fail("tolerance_mm must be positive");
  if (subsample_frames < 1) return fail("subsample_frames must be >= 1");
  if (max_components < 1) return fail("max_components must be >= 1");
  if (!(units_per_mm > 0) || !std::isfinite(units_per_mm)) return fail("units_per_mm must be a positive number");
  return true;
}

CompactGlbWriter::CompactGlbWriter(std::string path, std::string name, std::vector<Eigen::Vector3f> rest,
                                   std::vector<Eigen::Vector3i> triangles, CompactGlbOptions options)
    : path_(std::move(path)),
      name_(std::move(name)),
      rest_(std::move(rest)),
      triangles_(std::move(triangles)),
      options_(options) {
  std::string why;
  if (!options_.IsValid(&why)) throw Error(path_ + ": compact glTF options: " + why);
  const int nv = static_cast<int>(rest_.size());
  if (nv == 0) throw Error(path_ + ": the mesh has no vertices");
  if (triangles_.empty()) throw Error(path_ + ": the mesh has no triangles");
  for (size_t t = 0; t < triangles_.size(); ++t)
    for (int k = 0; k < 3; ++k)
      if (triangles_[t](k) < 0 || triangles_[t](k) >= nv)
        throw Error(path_ + ": triangle " + std::to_string(t) + " refers to vertex " +
                    std::to_string(triangles_[t](k)) + " of " + std::to_string(nv));
  for (int i = 0; i < nv; ++i)
    if (!rest_[i].allFinite()) throw Error(path_ + ": rest vertex " + std::to_string(i) + " is NaN or infinite");
  max_offset_mm_.assign(nv, 0.f);
  temp_path_ = path_ + ".frames.tmp";
  temp_ = std::fopen(temp_path_.c_str(), "w+b");
  if (!temp_) throw Error(path_ + ": cannot create the temporary frame file " + temp_path_);
}

CompactGlbWriter::~CompactGlbWriter() {
  if (temp_) std::fclose(temp_);
  std::error_code ec;
  std::filesystem::remove(temp_path_, ec);
}

void CompactGlbWriter::RegenerateFramesWith(FrameSource source) {
  if (frames_ > 0) throw Error(path_ + ": RegenerateFramesWith after the first frame");
  if (!source) throw Error(path_ + ": RegenerateFramesWith needs a frame source");
  source_ = std::move(source);
  if (temp_) std::fclose(temp_);
  temp_ = nullptr;
  std::error_code ec;
  std::filesystem::remove(temp_path_, ec);
}

void CompactGlbWriter::AddFrame(double time_s, const std::vector<Eigen::Vector3f>& positions_mm,
                                const Eigen::Quaternionf* head_rotation, const Eigen::Vector3f* head_translation_mm) {
  if (finished_) throw Error(path_ + ": AddFrame after Finish");
  const size_t nv = rest_.size();
  if (positions_mm.size() != nv)
    throw Error(path_ + ": frame " + std::to_string(frames_) + " has " + std::to_string(positions_mm.size()) +
                " vertices, the mesh has " + std::to_string(nv));
  if (!std::isfinite(time_s) || (!times_s_.empty() && !(time_s > times_s_.back())))
    throw Error(path_ + ": frame times must be finite and increase (frame " + std::to_string(frames_) + " at " +
                std::to_string(time_s) + " s)");
  const bool has_head = head_rotation || head_translation_mm;
  if (frames_ > 0 && has_head != (!head_rotations_.empty() || !head_translations_mm_.empty()))
    throw Error(path_ + ": give the head pose for every frame or for none (frame " + std::to_string(frames_) + ")");
  std::vector<float> d(3 * nv);
  for (size_t i = 0; i < nv; ++i) {
    if (!positions_mm[i].allFinite())
      throw Error(path_ + ": frame " + std::to_string(frames_) + " vertex " + std::to_string(i) +
                  " is NaN or infinite");
    const Eigen::Vector3f off = positions_mm[i] - rest_[i];
    for (int c = 0; c < 3; ++c) d[3 * i + c] = off(c);
    max_offset_mm_[i] = std::max(max_offset_mm_[i], off.norm());
  }
  if (!source_) {
    if (std::fwrite(d.data(), sizeof(float), d.size(), temp_) != d.size())
      throw Error(path_ + ": cannot write the temporary frame file " + temp_path_ + " (disk full?)");
    temp_bytes_ += sizeof(float) * d.size();
  }
  if (head_rotation) {
    if (!head_rotation->coeffs().allFinite() || head_rotation->norm() < 1e-6f)
      throw Error(path_ + ": head rotation of frame " + std::to_string(frames_) + " is not a rotation");
    head_rotations_.push_back(head_rotation->normalized());
  }
  if (head_translation_mm) {
    if (!head_translation_mm->allFinite())
      throw Error(path_ + ": head translation of frame " + std::to_string(frames_) + " is NaN");
    head_translations_mm_.push_back(*head_translation_mm);
  }
  times_s_.push_back(time_s);
  ++frames_;
}

CompactGlbReport CompactGlbWriter::Finish() {
  if (finished_) throw Error(path_ + ": Finish called twice");
  finished_ = true;
  if (frames_ == 0) throw Error(path_ + ": the animation has no frames");
  const int nv = static_cast<int>(rest_.size());
  const double tol = options_.tolerance_mm;
  // Vertices that never move by more than a tenth of the tolerance are left at rest (sparse).
  std::vector<uint32_t> moving;
  double static_error = 0;
  for (int i = 0; i < nv; ++i) {
    if (max_offset_mm_[i] > 0.1 * tol)
      moving.push_back(static_cast<uint32_t>(i));
    else
      static_error = std::max(static_error, static_cast<double>(max_offset_mm_[i]));
  }
  const Eigen::Index m = 3 * static_cast<Eigen::Index>(moving.size());
  std::vector<float> raw(3 * static_cast<size_t>(nv));
  std::vector<Eigen::Vector3f> regenerated;
  auto read_frame = [&](int f, Eigen::VectorXd* d) {
    if (source_) {  // the frame made again (the same arithmetic as AddFrame's offsets)
      regenerated.clear();
      source_(f, &regenerated);
      if (regenerated.size() != rest_.size())
        throw Error(path_ + ": the frame source gave " + std::to_string(regenerated.size()) + " vertices for frame " +
                    std::to_string(f) + ", the mesh has " + std::to_string(rest_.size()));
      for (size_t i = 0; i < rest_.size(); ++i) {
        const Eigen::Vector3f off = regenerated[i] - rest_[i];
        for (int c = 0; c < 3; ++c) raw[3 * i + c] = off(c);
      }
    } else if (std::fseek(temp_, static_cast<long>(sizeof(float) * raw.size() * f), SEEK_SET) != 0 ||
               std::fread(raw.data(), sizeof(float), raw.size(), temp_) != raw.size())
      throw Error(path_ + ": cannot read back frame " + std::to_string(f) + " from " + temp_path_);
    d->resize(m);
    for (size_t k = 0; k < moving.size(); ++k)
      for (int c = 0; c < 3; ++c) (*d)(3 * k + c) = raw[3 * moving[k] + c];
  };
  if (temp_) std::fflush(temp_);

  // 1. Principal components of a subsample spread over the take (eigenvectors of the Gram matrix).
  Eigen::MatrixXd basis(m, 0);
  if (m > 0) {
    const int s = std::min(frames_, options_.subsample_frames);
    Eigen::MatrixXd a(m, s);
    Eigen::VectorXd d;
    for (int j = 0; j < s; ++j) {
      const int f = s == 1 ? 0 : static_cast<int>(std::lround(static_cast<double>(j) * (frames_ - 1) / (s - 1)));
      read_frame(f, &d);
      a.col(j) = d;
    }
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(a.transpose() * a);
    const Eigen::VectorXd lambda = eig.eigenvalues().reverse();
    const Eigen::MatrixXd v = eig.eigenvectors().rowwise().reverse();
    int rank = 0;
    while (rank < s && lambda(rank) > 1e-12 * std::max(1e-300, lambda(0))) ++rank;
    rank = std::min(rank, options_.max_components);
    Eigen::MatrixXd full(m, rank);
    for (int k = 0; k < rank; ++k) full.col(k) = a * v.col(k) / std::sqrt(lambda(k));
    // The fewest components that fit the subsample within half the tolerance (binary search: the
    // error falls as components are added), so the verifying pass rarely needs to grow the basis.
    const Eigen::MatrixXd coeff = full.transpose() * a;
    auto fits = [&](int k) {
      const Eigen::MatrixXd r = a - full.leftCols(k) * coeff.topRows(k);
      for (int j = 0; j < s; ++j)
        if (MaxVertexError(r.col(j)) > 0.5 * tol) return false;
      return true;
    };
    int lo = 0, hi = rank;
    if (!fits(hi)) lo = hi;
    while (lo < hi) {
      const int mid = (lo + hi) / 2;
      if (fits(mid))
        hi = mid;
      else
        lo = mid + 1;
    }
    basis = full.leftCols(lo);
  }

  // 2. Every frame: project, and grow the basis by the residual where a vertex is off.
  CompactGlbReport report;
  report.frames = frames_;
  report.vertices = nv;
  report.moving_vertices = static_cast<int>(moving.size());
  std::vector<Eigen::VectorXd> weights(frames_);
  double worst = static_error;
  {
    Eigen::VectorXd d;
    for (int f = 0; f < frames_; ++f) {
      if (m == 0) break;
      read_frame(f, &d);
      Eigen::VectorXd w = basis.transpose() * d;
      Eigen::VectorXd r = d - basis * w;
      double err = MaxVertexError(r);
      for (int grow = 0; err > 0.9 * tol && basis.cols() < options_.max_components && grow < 4; ++grow) {
        Eigen::VectorXd b = r;
        b -= basis * (basis.transpose() * b);  // re-orthogonalise (Gram-Schmidt twice)
        const double len = b.norm();
        if (!(len > 1e-12)) break;
        b /= len;
        basis.conservativeResize(Eigen::NoChange, basis.cols() + 1);
        basis.col(basis.cols() - 1) = b;
        ++report.components_grown;
        w = basis.transpose() * d;
        r = d - basis * w;
        err = MaxVertexError(r);
      }
      worst = std::max(worst, err);
      weights[f] = w;
    }
  }
  const int nk = static_cast<int>(basis.cols());
  report.max_error_mm = worst;

  // 3. Targets players accept (issue 13, session 5). Players clamp morph weights to [0, 1] (Blender
  // 3.4's importer widens a shape key's slider only to the first key's weight), so component k's
  // weight range [lo_k, hi_k] (0 included) is folded into the base: base = rest + sum_k lo_k b_k,
  // target k = (hi_k - lo_k) b_k, weight (w - lo_k) / (hi_k - lo_k) in [0, 1]: one target per
  // component instead of a positive and a negated one, the same positions at every key and linear
  // between keys. The mesh's default weights give the rest face back.
  // KHR_mesh_quantization: each target is stored as normalized SHORT (a value decodes to q / 32767)
  // divided by its own scale c_k (its largest coordinate, in file units), and the weight carries
  // c_k: weight = c_k (w - lo_k) / (hi_k - lo_k) in [0, c_k]. Half a step is c_k / 65534 per
  // coordinate (0.00015 mm for a 10 mm component); every frame is verified below with the values
  // as written, and the targets stay float when the quantized file would exceed the tolerance.
  const float u = static_cast<float>(options_.units_per_mm);
  struct Target {
    int component;
    double lo, range;  // weights of the component, lo <= 0 <= lo + range
    double scale;      // c_k, file units
  };
  std::vector<Target> targets;
  for (int k = 0; k < nk; ++k) {
    double lo = 0, hi = 0;
    for (const auto& w : weights)
      if (k < w.size()) lo = std::min(lo, w(k)), hi = std::max(hi, w(k));
    const double range = hi - lo;
    const double scale = u * range * basis.col(k).cwiseAbs().maxCoeff();
    if (range > 1e-12 && scale > 1e-12) targets.push_back({k, lo, range, scale});
  }
  const int nt = static_cast<int>(targets.size());
  report.components = nt;
  // Base offsets (file units, moving vertices) and each target's stored values (the decoded value
  // as a player sees it, quantized or float) and weights per frame as written (float, c_k folded).
  Eigen::VectorXd base_offset = Eigen::VectorXd::Zero(m);
  for (const auto& t : targets) base_offset += (u * t.lo) * basis.col(t.component);
  Eigen::MatrixXf decoded_q(m, nt), decoded_f(m, nt);
  std::vector<std::vector<int16_t>> quantized(nt, std::vector<int16_t>(m));
  for (int t = 0; t < nt; ++t)
    for (Eigen::Index r = 0; r < m; ++r) {
      const double v = u * targets[t].range * basis(r, targets[t].component) / targets[t].scale;  // in [-1, 1]
      const long q = std::clamp(std::lround(32767.0 * v), -32767L, 32767L);
      quantized[t][r] = static_cast<int16_t>(q);
      decoded_q(r, t) = static_cast<float>(q) / 32767.f;
      decoded_f(r, t) = static_cast<float>(v);
    }
  auto written_weights = [&](int f) {
    Eigen::VectorXf w(nt);
    for (int t = 0; t < nt; ++t) {
      const int k = targets[t].component;
      const double wk = k < weights[f].size() ? weights[f](k) : 0.0;
      w(t) = static_cast<float>(targets[t].scale * std::clamp((wk - targets[t].lo) / targets[t].range, 0.0, 1.0));
    }
    return w;
  };
  std::vector<Eigen::Vector3f> base_mm = rest_;
  for (size_t j = 0; j < moving.size(); ++j)
    for (int c = 0; c < 3; ++c)
      base_mm[moving[j]](c) += static_cast<float>(base_offset(3 * static_cast<Eigen::Index>(j) + c) / u);
  std::vector<float> base_units(3 * static_cast<size_t>(nv));
  for (int i = 0; i < nv; ++i)
    for (int c = 0; c < 3; ++c) base_units[3 * i + c] = u * base_mm[i](c);

  // 4. One pass over the frames: every vertex of every frame as a player rebuilds it from the
  // stored values (float arithmetic), and the normal offsets per target by least squares over the
  // frames, sum_f |dn_f - N w_f|^2, with the weights as written (so N is in the targets' scale).
  const std::vector<Eigen::Vector3f> base_normals = gltf::UnitVertexNormals(base_mm, triangles_);
  Eigen::MatrixXd normal_basis;  // 3 nv x nt
  double worst_quantized = static_error;
  {
    const bool normals = options_.write_normals && options_.write_normal_targets && nt > 0;
    Eigen::MatrixXd p, q;
    if (normals) p = Eigen::MatrixXd::Zero(3 * nv, nt), q = Eigen::MatrixXd::Zero(nt, nt);
    Eigen::VectorXf base_moving(m);
    for (size_t j = 0; j < moving.size(); ++j)
      for (int c = 0; c < 3; ++c) base_moving(3 * j + c) = base_units[3 * moving[j] + c];
    std::vector<Eigen::Vector3f> pos(nv);
    Eigen::VectorXd d;
    for (int f = 0; f < frames_ && nt > 0; ++f) {
      read_frame(f, &d);  // also fills raw (every vertex)
      const Eigen::VectorXf w = written_weights(f);
      const Eigen::VectorXf played = base_moving + decoded_q * w;
      for (size_t j = 0; j < moving.size(); ++j) {
        const Eigen::Index r = 3 * static_cast<Eigen::Index>(j);
        const Eigen::Vector3f truth_mm = rest_[moving[j]] + d.segment<3>(r).cast<float>();
        const Eigen::Vector3f played_mm = played.segment<3>(r) / u;
        worst_quantized = std::max(worst_quantized, static_cast<double>((played_mm - truth_mm).norm()));
      }
      if (!normals) continue;
      for (int i = 0; i < nv; ++i) pos[i] = rest_[i] + Eigen::Vector3f(raw[3 * i], raw[3 * i + 1], raw[3 * i + 2]);
      const auto n = gltf::UnitVertexNormals(pos, triangles_);
      Eigen::VectorXd dn(3 * nv);
      for (int i = 0; i < nv; ++i)
        for (int c = 0; c < 3; ++c) dn(3 * i + c) = n[i](c) - base_normals[i](c);
      const Eigen::VectorXd wd = w.cast<double>();
      p.noalias() += dn * wd.transpose();
      q.noalias() += wd * wd.transpose();
    }
    if (normals) {
      q.diagonal().array() += 1e-9 * std::max(1e-300, q.diagonal().maxCoeff());
      normal_basis = q.ldlt().solve(p.transpose()).transpose();
    }
  }
  report.quantized = options_.quantize_targets && nt > 0 && worst_quantized <= tol;
  if (report.quantized) report.max_error_mm = worst_quantized;

  // 5. The glTF: the base mesh, sparse targets, weights + head animation.
  tinygltf::Model model;
  model.asset.version = "2.0";
  model.asset.generator = "facecap (compact deformation basis)";
  model.buffers.resize(1);
  if (report.quantized && nt > 0) {
    model.extensionsUsed.push_back("KHR_mesh_quantization");
    model.extensionsRequired.push_back("KHR_mesh_quantization");
  }
  tinygltf::Primitive prim;
  prim.mode = TINYGLTF_MODE_TRIANGLES;
  {
    prim.attributes["POSITION"] = gltf::AddVec3(&model, base_units, true, TINYGLTF_TARGET_ARRAY_BUFFER);
    if (options_.write_normals) {
      std::vector<float> xyz(3 * static_cast<size_t>(nv));
      for (int i = 0; i < nv; ++i)
        for (int k = 0; k < 3; ++k) xyz[3 * i + k] = base_normals[i](k);
      prim.attributes["NORMAL"] = gltf::AddVec3(&model, xyz, false, TINYGLTF_TARGET_ARRAY_BUFFER);
    }
    std::vector<uint32_t> idx;
    for (const auto& t : triangles_)
      for (int k = 0; k < 3; ++k) idx.push_back(static_cast<uint32_t>(t(k)));
    const int view =
        gltf::AddView(&model, idx.data(), idx.size() * sizeof(uint32_t), TINYGLTF_TARGET_ELEMENT_ARRAY_BUFFER);
    prim.indices = gltf::AddAccessor(&model, view, TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT, TINYGLTF_TYPE_SCALAR,
                                     idx.size(), {0.0}, {static_cast<double>(nv - 1)});
  }
  // Normals move on the moving vertices and their neighbours: the rows where any target is not
  // (nearly) zero.
  std::vector<uint32_t> normal_rows;
  if (nt > 0 && options_.write_normals && options_.write_normal_targets)
    for (int i = 0; i < nv; ++i)
      if (normal_basis.middleRows(3 * i, 3).cwiseAbs().maxCoeff() > 1e-6)
        normal_rows.push_back(static_cast<uint32_t>(i));
  const int moving_view =
      moving.empty() ? -1 : gltf::AddView(&model, moving.data(), moving.size() * sizeof(uint32_t), 0);
  const int normal_view =
      normal_rows.empty() ? -1 : gltf::AddView(&model, normal_rows.data(), normal_rows.size() * sizeof(uint32_t), 0);
  tinygltf::Value::Array target_names;
  std::vector<double> default_weights(nt);
  for (int t = 0; t < nt; ++t) {
    std::map<std::string, int> target;
    if (report.quantized) {
      target["POSITION"] = gltf::AddSparseShortVec3(&model, nv, moving_view, moving.size(), quantized[t], true);
    } else {
      std::vector<float> xyz(m);
      for (Eigen::Index r = 0; r < m; ++r) xyz[r] = decoded_f(r, t);
      target["POSITION"] = gltf::AddSparseVec3(&model, nv, moving_view, moving.size(), xyz, true);
    }
    if (normal_view >= 0) {
      std::vector<float> n(3 * normal_rows.size());
      for (size_t j = 0; j < normal_rows.size(); ++j)
        for (int c = 0; c < 3; ++c) n[3 * j + c] = static_cast<float>(normal_basis(3 * normal_rows[j] + c, t));
      target["NORMAL"] = gltf::AddSparseVec3(&model, nv, normal_view, normal_rows.size(), n, false);
    }
    prim.targets.push_back(target);
    char name[32];
    std::snprintf(name, sizeof(name), "component_%03d", targets[t].component);
    target_names.emplace_back(std::string(name));
    default_weights[t] = static_cast<float>(targets[t].scale * std::max(0.0, -targets[t].lo / targets[t].range));
  }
  tinygltf::Mesh mesh;
  mesh.name = name_;
  mesh.primitives.push_back(prim);
  mesh.weights = default_weights;
  if (nt > 0) {
    tinygltf::Value::Object extras;
    extras["targetNames"] = tinygltf::Value(target_names);
    mesh.extras = tinygltf::Value(extras);
  }
  model.meshes.push_back(mesh);
  gltf::AddSingleNodeScene(&model, name_);

  tinygltf::Animation anim;
  anim.name = name_ + "_performance";
  const int in_acc = gltf::AddKeyTimes(&model, times_s_);
  if (nt > 0) {
    std::vector<float> w(static_cast<size_t>(frames_) * nt, 0.f);
    for (int f = 0; f < frames_; ++f) {
      const Eigen::VectorXf wf = written_weights(f);
      for (int t = 0; t < nt; ++t) w[static_cast<size_t>(f) * nt + t] = wf(t);
    }
    gltf::AddWeightsChannel(&model, &anim, 0, in_acc, w);
  }
  gltf::AddNodeTrsChannels(&model, &anim, 0, in_acc, head_rotations_, head_translations_mm_, u);
  if (!anim.channels.empty()) model.animations.push_back(anim);
  const std::string bytes = gltf::ToGlbBytes(&model, path_);
  WriteFileAtomically(path_, bytes);
  report.bytes = bytes.size();
  report.duration_s = model.accessors[in_acc].maxValues[0];
  report.temp_bytes = temp_bytes_;
  return report;
}

CompactGlbReport ExportCompactGlb(const MeshAnimation& a, const std::string& path, const CompactGlbOptions& options) {
  if (a.frames_mm.size() != a.times_s.size())
    throw Error(path + ": " + std::to_string(a.frames_mm.size()) + " frames but " + std::to_string(a.times_s.size()) +
                " times");
  if (!a.head_rotations.empty() && a.head_rotations.size() != a.frames_mm.size())
    throw Error(path + ": head rotations for " + std::to_string(a.head_rotations.size()) + " of " +
                std::to_string(a.frames_mm.size()) + " frames");
  if (!a.head_translations_mm.empty() && a.head_translations_mm.size() != a.frames_mm.size())
    throw Error(path + ": head translations for " + std::to_string(a.head_translations_mm.size()) + " of " +
                std::to_string(a.frames_mm.size()) + " frames");
  CompactGlbWriter writer(path, a.name, a.rest_positions_mm, a.triangles, options);
  for (size_t f = 0; f < a.frames_mm.size(); ++f)
    writer.AddFrame(a.times_s[f], a.frames_mm[f], a.head_rotations.empty() ? nullptr : &a.head_rotations[f],
                    a.head_translations_mm.empty() ? nullptr : &a.head_translations_mm[f]);
  return writer.Finish();
}

}  // namespace facecap::io
