#include "facecap/perform/arkit_channels.h"

#include <algorithm>
#include <cctype>
#include <cmath>

#include "facecap/core/error.h"

namespace facecap::perform {
namespace {

std::string Canonical(const std::string& s) {
  std::string out;
  for (char c : s)
    if (c != '_' && c != '.' && c != ' ' && c != '-')
      out.push_back(static_cast<char>(std::tolower(static_cast<unsigned char>(c))));
  return out;
}

double Clamp01(double x) { return std::isfinite(x) ? std::clamp(x, 0.0, 1.0) : 0.0; }

int Index(const char* name) { return *ArkitChannelIndex(name); }

int FindLabel(const std::vector<std::string>& labels, std::initializer_list<const char*> names) {
  for (const char* n : names)
    for (size_t i = 0; i < labels.size(); ++i)
      if (Canonical(labels[i]) == Canonical(n)) return static_cast<int>(i);
  return -1;
}

}  // namespace

const std::array<std::string, kArkitChannelCount>& ArkitChannelNames() {
  static const std::array<std::string, kArkitChannelCount> names = {
      "eyeBlinkLeft",      "eyeLookDownLeft",    "eyeLookInLeft",
      "eyeLookOutLeft",    "eyeLookUpLeft",      "eyeSquintLeft",
      "eyeWideLeft",       "eyeBlinkRight",      "eyeLookDownRight",
      "eyeLookInRight",    "eyeLookOutRight",    "eyeLookUpRight",
      "eyeSquintRight",    "eyeWideRight",       "jawForward",
      "jawLeft",           "jawRight",           "jawOpen",
      "mouthClose",        "mouthFunnel",        "mouthPucker",
      "mouthLeft",         "mouthRight",         "mouthSmileLeft",
      "mouthSmileRight",   "mouthFrownLeft",     "mouthFrownRight",
      "mouthDimpleLeft",   "mouthDimpleRight",   "mouthStretchLeft",
      "mouthStretchRight", "mouthRollLower",     "mouthRollUpper",
      "mouthShrugLower",   "mouthShrugUpper",    "mouthPressLeft",
      "mouthPressRight",   "mouthLowerDownLeft", "mouthLowerDownRight",
      "mouthUpperUpLeft",  "mouthUpperUpRight",  "browDownLeft",
      "browDownRight",     "browInnerUp",        "browOuterUpLeft",
      "browOuterUpRight",  "cheekPuff",          "cheekSquintLeft",
      "cheekSquintRight",  "noseSneerLeft",      "noseSneerRight",
      "tongueOut"};
  return names;
}

std::optional<int> ArkitChannelIndex(const std::string& name) {
  const auto& names = ArkitChannelNames();
  auto find = [&](const std::string& c) -> std::optional<int> {
    for (int i = 0; i < kArkitChannelCount; ++i)
      if (Canonical(names[i]) == c) return i;
    return std::nullopt;
  };
  const std::string c = Canonical(name);
  if (c.empty()) return std::nullopt;
  if (const auto i = find(c)) return i;
  // Side suffixes as ICT-FaceKit and Blender spell them: "mouthSmile_L", "eyeBlink.R"; a one-sided
  // half of a two-sided ARKit shape ("browInnerUp_L") maps to that shape.
  for (const char* suffix : {"_L", ".L", "_R", ".R", "_l", "_r"}) {
    const std::string sfx(suffix);
    if (name.size() > sfx.size() && name.compare(name.size() - sfx.size(), sfx.size(), sfx) == 0) {
      const std::string base = Canonical(name.substr(0, name.size() - sfx.size()));
      const bool left = sfx.back() == 'L' || sfx.back() == 'l';
      if (const auto i = find(base + (left ? "left" : "right"))) return i;
      if (const auto i = find(base)) return i;
    }
  }
  return std::nullopt;
}

std::string LiveLinkName(const std::string& arkit_name) {
  std::string s = arkit_name;
  if (!s.empty()) s[0] = static_cast<char>(std::toupper(static_cast<unsigned char>(s[0])));
  return s;
}

bool ArkitMappingOptions::IsValid(std::string* error) const {
  for (double v : {lateral_full_mm, forward_full_mm, puff_full_mm, roll_full_mm, shrug_full_mm, lid_drop_full_mm,
                   lid_rise_full_mm})
    if (!(v > 0) || !std::isfinite(v)) {
      if (error) *error = "ARKit mapping: full-scale displacements must be positive";
      return false;
    }
  if (!(blink_closed_fraction >= 0 && blink_closed_fraction < 1) || !(wide_open_fraction > 1)) {
    if (error) *error = "ARKit mapping: blink_closed_fraction must be in [0, 1) and wide_open_fraction > 1";
    return false;
  }
  return true;
}

const std::vector<std::pair<int, std::vector<ArkitMuscleTerm>>>& ArkitMuscleRules() {
  // Waters' muscles to the FACS-like ARKit shapes they produce (Ekman & Friesen's action units:
  // frontalis = AU1/AU2, corrugator = AU4, orbicularis oculi = AU6/AU7, levator labii = AU9/AU10,
  // zygomatic major = AU12, risorius = AU20, depressor anguli oris = AU15, orbicularis oris = AU18).
  static const std::vector<std::pair<int, std::vector<ArkitMuscleTerm>>> rules = {
      {Index("browInnerUp"), {{"frontalis_inner_l", 0.5}, {"frontalis_inner_r", 0.5}}},
      {Index("browOuterUpLeft"), {{"frontalis_outer_l", 1.0}}},
      {Index("browOuterUpRight"), {{"frontalis_outer_r", 1.0}}},
      {Index("browDownLeft"), {{"corrugator_l", 1.0}}},
      {Index("browDownRight"), {{"corrugator_r", 1.0}}},
      {Index("eyeSquintLeft"), {{"orbicularis_oculi_l", 1.0}}},
      {Index("eyeSquintRight"), {{"orbicularis_oculi_r", 1.0}}},
      {Index("cheekSquintLeft"), {{"orbicularis_oculi_l", 0.5}, {"zygomatic_major_l", 0.5}}},
      {Index("cheekSquintRight"), {{"orbicularis_oculi_r", 0.5}, {"zygomatic_major_r", 0.5}}},
      {Index("noseSneerLeft"), {{"levator_labii_superioris_l", 1.0}}},
      {Index("noseSneerRight"), {{"levator_labii_superioris_r", 1.0}}},
      {Index("mouthUpperUpLeft"), {{"levator_labii_superioris_l", 1.0}}},
      {Index("mouthUpperUpRight"), {{"levator_labii_superioris_r", 1.0}}},
      {Index("mouthSmileLeft"), {{"zygomatic_major_l", 1.0}}},
      {Index("mouthSmileRight"), {{"zygomatic_major_r", 1.0}}},
      {Index("mouthDimpleLeft"), {{"risorius_l", 0.3}, {"zygomatic_major_l", 0.3}}},
      {Index("mouthDimpleRight"), {{"risorius_r", 0.3}, {"zygomatic_major_r", 0.3}}},
      {Index("mouthStretchLeft"), {{"risorius_l", 1.0}}},
      {Index("mouthStretchRight"), {{"risorius_r", 1.0}}},
      {Index("mouthFrownLeft"), {{"depressor_anguli_oris_l", 1.0}}},
      {Index("mouthFrownRight"), {{"depressor_anguli_oris_r", 1.0}}},
      {Index("mouthLowerDownLeft"), {{"depressor_anguli_oris_l", 0.5}}},
      {Index("mouthLowerDownRight"), {{"depressor_anguli_oris_r", 0.5}}},
      {Index("mouthPucker"), {{"orbicularis_oris", 1.0}}},
      {Index("mouthFunnel"), {{"orbicularis_oris", 0.5}}},
  };
  return rules;
}

ArkitMapper::ArkitMapper(const face::FaceModel& face, const Correspondences& correspondences,
                         ArkitMappingOptions options)
    : face_(face), options_(options) {
  std::string why;
  if (!options_.IsValid(&why)) throw Error(why);
  correspondences.CheckAgainstMesh(face_.rest().VertexCount(), "ARKit mapping");
  for (const auto& [channel, terms] : ArkitMuscleRules()) {
    std::vector<std::pair<int, double>> dofs;
    for (const auto& t : terms) {
      const int d = face_.FindDof(t.muscle);
      if (d >= 0 && d != face_.JawDof()) dofs.emplace_back(d, t.weight);
    }
    if (!dofs.empty()) muscle_rules_.emplace_back(channel, dofs);
  }
  marker_vertex_.assign(correspondences.marker_count(), -1);
  for (const auto& [m, v] : correspondences.Pairs()) marker_vertex_[m] = v;
  const auto& labels = correspondences.marker_names();
  auto paired = [&](int i) { return i >= 0 && marker_vertex_[i] >= 0 ? i : -1; };
  upper_lip_ = paired(FindLabel(labels, {"upper_lip", "lip_upper"}));
  lower_lip_ = paired(FindLabel(labels, {"lower_lip", "lip_lower"}));
  mouth_l_ = paired(FindLabel(labels, {"mouth_l", "mouth_corner_l", "lip_corner_l"}));
  mouth_r_ = paired(FindLabel(labels, {"mouth_r", "mouth_corner_r", "lip_corner_r"}));
  cheek_l_ = paired(FindLabel(labels, {"cheek_l"}));
  cheek_r_ = paired(FindLabel(labels, {"cheek_r"}));
  eyelid_[0] = {paired(FindLabel(labels, {"eyelid_upper_l", "upper_lid_l", "lid_upper_l"})),
                paired(FindLabel(labels, {"eyelid_lower_l", "lower_lid_l", "lid_lower_l"}))};
  eyelid_[1] = {paired(FindLabel(labels, {"eyelid_upper_r", "upper_lid_r", "lid_upper_r"})),
                paired(FindLabel(labels, {"eyelid_lower_r", "lower_lid_r", "lid_lower_r"}))};
  for (auto& eye : eyelid_)  // a lower lid alone says nothing; an upper lid alone is read by its drop
    if (eye[0] < 0) eye = {-1, -1};
}

ArkitValues ArkitMapper::Map(const Eigen::VectorXd& dofs, const std::vector<Eigen::Vector3d>& targets_mm) const {
  if (dofs.size() != face_.DofCount())
    throw Error("ARKit mapping: " + std::to_string(dofs.size()) + " DOFs, the face has " +
                std::to_string(face_.DofCount()));
  if (targets_mm.size() != marker_vertex_.size())
    throw Error("ARKit mapping: " + std::to_string(targets_mm.size()) + " marker targets, the correspondences have " +
                std::to_string(marker_vertex_.size()));
  ArkitValues v;
  v.fill(0.0);
  for (const auto& [channel, terms] : muscle_rules_) {
    double sum = 0;
    for (const auto& [d, w] : terms) sum += w * dofs[d];
    v[channel] = Clamp01(sum);
  }
  const int jaw = face_.JawDof();
  const double jaw_max = face_.DofMax(jaw);
  if (jaw_max > 0) v[Index("jawOpen")] = Clamp01(dofs[jaw] / jaw_max);

  // Residuals at the marker vertices: what the muscles and the jaw do not explain.
  std::vector<int> ids, which;
  for (size_t m = 0; m < marker_vertex_.size(); ++m)
    if (marker_vertex_[m] >= 0 && targets_mm[m].allFinite()) {
      ids.push_back(marker_vertex_[m]);
      which.push_back(static_cast<int>(m));
    }
  std::vector<Eigen::Vector3d> residual(marker_vertex_.size(), Eigen::Vector3d::Constant(std::nan("")));
  std::vector<Eigen::Vector3d> target(marker_vertex_.size(), Eigen::Vector3d::Constant(std::nan("")));
  if (!ids.empty()) {
    std::vector<double> d(dofs.data(), dofs.data() + dofs.size());
    std::vector<Eigen::Vector3f> solved;
    face_.DeformVertices(face_.ClampDofs(d), ids, &solved);
    for (size_t k = 0; k < which.size(); ++k) {
      residual[which[k]] = targets_mm[which[k]] - solved[k].cast<double>();
      target[which[k]] = targets_mm[which[k]];
    }
  }
  auto have = [&](int m) { return m >= 0 && residual[m].allFinite(); };
  const ArkitMappingOptions& o = options_;
  // Both lips and corners shifted together sideways: mouthLeft/Right (+X is the subject's left).
  {
    double sum = 0;
    int n = 0;
    for (int m : {upper_lip_, lower_lip_, mouth_l_, mouth_r_})
      if (have(m)) sum += residual[m].x(), ++n;
    if (n > 0) {
      v[Index("mouthLeft")] = Clamp01(sum / n / o.lateral_full_mm);
      v[Index("mouthRight")] = Clamp01(-sum / n / o.lateral_full_mm);
    }
  }
  // The lower lip relative to the upper: the jaw sideways and forward.
  if (have(lower_lip_)) {
    const Eigen::Vector3d jaw_shift =
        have(upper_lip_) ? Eigen::Vector3d(residual[lower_lip_] - residual[upper_lip_]) : residual[lower_lip_];
    v[Index("jawLeft")] = Clamp01(jaw_shift.x() / o.lateral_full_mm);
    v[Index("jawRight")] = Clamp01(-jaw_shift.x() / o.lateral_full_mm);
    v[Index("jawForward")] = Clamp01(jaw_shift.z() / o.forward_full_mm);
    v[Index("mouthRollLower")] = Clamp01(-residual[lower_lip_].z() / o.roll_full_mm);
    v[Index("mouthShrugLower")] = Clamp01(residual[lower_lip_].y() / o.shrug_full_mm);
  }
  if (have(upper_lip_)) {
    v[Index("mouthRollUpper")] = Clamp01(-residual[upper_lip_].z() / o.roll_full_mm);
    v[Index("mouthShrugUpper")] = Clamp01(residual[upper_lip_].y() / o.shrug_full_mm);
  }
  {
    double sum = 0;
    int n = 0;
    for (int m : {cheek_l_, cheek_r_})
      if (have(m)) sum += residual[m].z(), ++n;
    if (n > 0) v[Index("cheekPuff")] = Clamp01(sum / n / o.puff_full_mm);
  }
  // Eyes: the eyelid gap against the neutral gap (the rest vertices' distance).
  const char* blink[2] = {"eyeBlinkLeft", "eyeBlinkRight"};
  const char* wide[2] = {"eyeWideLeft", "eyeWideRight"};
  for (int e = 0; e < 2; ++e) {
    const int up = eyelid_[e][0], lo = eyelid_[e][1];
    if (up < 0 || !have(up)) continue;
    const auto& rest = face_.rest().positions_mm;
    if (lo < 0) {  // the upper lid alone: its drop below (or rise above) its rest vertex
      const double drop_mm = rest[marker_vertex_[up]].y() - target[up].y();
      v[Index(blink[e])] = Clamp01(drop_mm / o.lid_drop_full_mm);
      v[Index(wide[e])] = Clamp01(-drop_mm / o.lid_rise_full_mm);
      continue;
    }
    if (!have(lo)) continue;
    const double gap0 = (rest[marker_vertex_[up]] - rest[marker_vertex_[lo]]).cast<double>().norm();
    if (!(gap0 > 1e-6)) continue;
    const double ratio = (target[up] - target[lo]).norm() / gap0;
    v[Index(blink[e])] = Clamp01((1.0 - ratio) / (1.0 - o.blink_closed_fraction));
    v[Index(wide[e])] = Clamp01((ratio - 1.0) / (o.wide_open_fraction - 1.0));
  }
  return v;
}

std::vector<std::string> ArkitMapper::DrivenChannels() const {
  std::vector<bool> driven(kArkitChannelCount, false);
  for (const auto& r : muscle_rules_) driven[r.first] = true;
  if (face_.DofMax(face_.JawDof()) > 0) driven[Index("jawOpen")] = true;
  if (upper_lip_ >= 0 || lower_lip_ >= 0 || mouth_l_ >= 0 || mouth_r_ >= 0)
    driven[Index("mouthLeft")] = driven[Index("mouthRight")] = true;
  if (lower_lip_ >= 0)
    for (const char* c : {"jawLeft", "jawRight", "jawForward", "mouthRollLower", "mouthShrugLower"})
      driven[Index(c)] = true;
  if (upper_lip_ >= 0) driven[Index("mouthRollUpper")] = driven[Index("mouthShrugUpper")] = true;
  if (cheek_l_ >= 0 || cheek_r_ >= 0) driven[Index("cheekPuff")] = true;
  if (eyelid_[0][0] >= 0) driven[Index("eyeBlinkLeft")] = driven[Index("eyeWideLeft")] = true;
  if (eyelid_[1][0] >= 0) driven[Index("eyeBlinkRight")] = driven[Index("eyeWideRight")] = true;
  std::vector<std::string> out;
  for (int i = 0; i < kArkitChannelCount; ++i)
    if (driven[i]) out.push_back(ArkitChannelNames()[i]);
  return out;
}

}  // namespace facecap::perform
