#include "facecap/perform/setup_file.h"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>

#include "facecap/capture/rig_json.h"
#include "facecap/core/error.h"
#include "facecap/core/file_io.h"
#include "facecap/core/json_file.h"
#include "facecap/tracking/marker_layout.h"
#include "facecap/tracking/marker_tracker.h"

namespace facecap::perform {

const char* DeformModeName(DeformMode mode) { return mode == DeformMode::kPhysical ? "physical" : "geometric"; }

std::optional<DeformMode> ParseDeformMode(const std::string& name) {
  if (name == "geometric") return DeformMode::kGeometric;
  if (name == "physical") return DeformMode::kPhysical;
  return std::nullopt;
}

namespace {

using nlohmann::json;

std::string StringField(const json& j, const char* key, const std::string& where) {
  if (!j.contains(key) || j[key].is_null()) return "";
  if (!j[key].is_string()) throw Error(where + key + ": must be a string");
  return j[key].get<std::string>();
}

json OpaqueField(const json& j, const char* key, const std::string& where) {
  if (!j.contains(key) || j[key].is_null()) return nullptr;
  if (!j[key].is_object() && !j[key].is_array()) throw Error(where + key + ": must be an object");
  return j[key];
}

}  // namespace

json SetupToJson(const SetupFile& s) {
  json j;
  j["format"] = "facecap-setup";
  j["version"] = SetupFile::kVersion;
  j["rig"] = s.rig ? RigToJson(*s.rig) : json(nullptr);
  j["rig_path"] = s.rig_path;
  j["colour_predicate"] = s.colour_predicate ? s.colour_predicate->ToJson() : json(nullptr);
  j["marker_layout"] = s.marker_layout;
  auto pixels = [](const std::vector<Eigen::Vector2d>& v) {
    json a = json::array();
    for (const auto& p : v) a.push_back({p.x(), p.y()});
    return a;
  };
  j["marker_template"] = {{"left_px", pixels(s.template_left_px)}, {"right_px", pixels(s.template_right_px)}};
  j["tracker_options"] = s.tracker_options;
  json neutral = json::array();
  for (const auto& p : s.neutral_in_head_mm) {
    if (p.allFinite())
      neutral.push_back({p.x(), p.y(), p.z()});
    else
      neutral.push_back(nullptr);
  }
  j["neutral_in_head_mm"] = neutral;
  j["mesh_path"] = s.mesh_path;
  j["muscle_rig_path"] = s.muscle_rig_path;
  j["muscle_rig"] = s.muscle_rig;
  j["character"] =
      s.character_path.empty() ? json(nullptr) : json{{"path", s.character_path}, {"shapes", s.character_shapes}};
  j["actor_fit"] = s.actor_fit;
  j["correspondences"] = s.correspondences.ToJson();
  j["rbf_options"] = {{"kernel", RbfKernelName(s.rbf_options.kernel)},
                      {"shape_mm", s.rbf_options.shape_mm},
                      {"smoothing", s.rbf_options.smoothing}};
  j["rbf"] = s.rbf && s.rbf->IsFitted() ? s.rbf->ToJson() : json(nullptr);
  j["ik"] = s.ik.ToJson();
  j["mode"] = DeformModeName(s.mode);
  j["corrective"] = {{"kind", CorrectiveKindName(s.corrective.kind)},
                     {"radius_mm", s.corrective.radius_mm},
                     {"regularisation", s.corrective.regularisation},
                     {"bound_factor", s.corrective.bound_factor},
                     {"to_measured_targets", s.corrective.to_measured_targets},
                     {"min_muscle_weight", s.corrective.min_muscle_weight},
                     {"trust_full_below", s.corrective.trust_full_below},
                     {"trust_none_above", s.corrective.trust_none_above},
                     {"plate_share", s.corrective.plate_share}};
  return j;
}

SetupFile SetupFromJson(const json& j, const std::string& where) {
  const std::string w = where + ": ";
  if (!j.is_object()) throw Error(where + ": the setup must be a JSON object");
  if (j.contains("format") && j["format"] != "facecap-setup") throw Error(w + "format: expected \"facecap-setup\"");
  if (!j.contains("version") || !j["version"].is_number_integer())
    throw Error(w + "version: missing or not an integer");
  if (JsonInt(j["version"], w + "version") != SetupFile::kVersion)
    throw Error(w + "version: " + std::to_string(JsonInt(j["version"], w + "version")) +
                " is not supported (this facecap reads version " + std::to_string(SetupFile::kVersion) + ")");
  SetupFile s;
  if (j.contains("rig") && !j["rig"].is_null()) s.rig = RigFromJson(j["rig"], w + "rig");
  s.rig_path = StringField(j, "rig_path", w);
  if (j.contains("colour_predicate") && !j["colour_predicate"].is_null())
    s.colour_predicate = ColourPredicate::FromJson(j["colour_predicate"], w + "colour_predicate");
  s.marker_layout = OpaqueField(j, "marker_layout", w);
  if (j.contains("marker_template") && !j["marker_template"].is_null()) {
    const auto& t = j["marker_template"];
    if (!t.is_object()) throw Error(w + "marker_template: must be {\"left_px\": [...], \"right_px\": [...]}");
    for (const char* side : {"left_px", "right_px"}) {
      auto& out = std::string(side) == "left_px" ? s.template_left_px : s.template_right_px;
      if (!t.contains(side) || t[side].is_null()) continue;
      if (!t[side].is_array()) throw Error(w + "marker_template." + side + ": must be an array of [x, y]");
      for (size_t i = 0; i < t[side].size(); ++i) {
        const auto& p = t[side][i];
        if (!p.is_array() || p.size() != 2 || !p[0].is_number() || !p[1].is_number())
          throw Error(w + "marker_template." + side + "[" + std::to_string(i) + "]: must be [x, y] (px)");
        out.emplace_back(p[0].get<double>(), p[1].get<double>());
      }
    }
    if (!s.template_right_px.empty() && s.template_right_px.size() != s.template_left_px.size())
      throw Error(w + "marker_template.right_px: " + std::to_string(s.template_right_px.size()) + " positions for " +
                  std::to_string(s.template_left_px.size()) + " in left_px");
  }
  s.tracker_options = OpaqueField(j, "tracker_options", w);
  // Checked by their own parsers now, so a bad field is named when the setup is loaded.
  if (!s.marker_layout.is_null()) MarkerLayoutFromJson(s.marker_layout, w + "marker_layout");
  if (!s.tracker_options.is_null()) TrackerOptions::FromJson(s.tracker_options, w + "tracker_options");
  if (j.contains("neutral_in_head_mm") && !j["neutral_in_head_mm"].is_null()) {
    const auto& a = j["neutral_in_head_mm"];
    if (!a.is_array()) throw Error(w + "neutral_in_head_mm: must be an array of [x, y, z] or null");
    for (size_t i = 0; i < a.size(); ++i) {
      const std::string at = w + "neutral_in_head_mm[" + std::to_string(i) + "]";
      if (a[i].is_null()) {
        s.neutral_in_head_mm.push_back(Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN()));
        continue;
      }
      if (!a[i].is_array() || a[i].size() != 3 || !a[i][0].is_number() || !a[i][1].is_number() || !a[i][2].is_number())
        throw Error(at + ": must be [x, y, z] (mm) or null");
      s.neutral_in_head_mm.emplace_back(a[i][0].get<double>(), a[i][1].get<double>(), a[i][2].get<double>());
    }
  }
  s.mesh_path = StringField(j, "mesh_path", w);
  s.muscle_rig_path = StringField(j, "muscle_rig_path", w);
  s.muscle_rig = OpaqueField(j, "muscle_rig", w);
  if (j.contains("character") && !j["character"].is_null()) {
    const json& c = j["character"];
    if (!c.is_object() || !c.contains("path") || !c["path"].is_string() || c["path"].get<std::string>().empty())
      throw Error(w + "character: must be {\"path\": \"CHARACTER.glb or NEUTRAL.obj\", \"shapes\": [...]} or null");
    s.character_path = c["path"].get<std::string>();
    if (c.contains("shapes") && !c["shapes"].is_null()) {
      if (!c["shapes"].is_array()) throw Error(w + "character.shapes: must be an array of OBJ paths");
      for (size_t i = 0; i < c["shapes"].size(); ++i) {
        if (!c["shapes"][i].is_string())
          throw Error(w + "character.shapes[" + std::to_string(i) + "]: must be a path (string)");
        s.character_shapes.push_back(c["shapes"][i].get<std::string>());
      }
    }
    if (!s.mesh_path.empty()) throw Error(w + "character: a setup names a mesh_path or a character, not both");
  }
  s.actor_fit = OpaqueField(j, "actor_fit", w);
  if (j.contains("correspondences") && !j["correspondences"].is_null())
    s.correspondences = Correspondences::FromJson(j["correspondences"], w + "correspondences");
  if (!s.neutral_in_head_mm.empty() && s.correspondences.marker_count() > 0 &&
      static_cast<int>(s.neutral_in_head_mm.size()) != s.correspondences.marker_count())
    throw Error(w + "neutral_in_head_mm: " + std::to_string(s.neutral_in_head_mm.size()) +
                " markers, but correspondences has " + std::to_string(s.correspondences.marker_count()));
  if (j.contains("rbf_options") && !j["rbf_options"].is_null()) {
    const auto& o = j["rbf_options"];
    if (!o.is_object()) throw Error(w + "rbf_options: must be an object");
    if (o.contains("kernel")) {
      const auto k = o["kernel"].is_string() ? ParseRbfKernel(o["kernel"].get<std::string>()) : std::nullopt;
      if (!k)
        throw Error(w +
                    "rbf_options.kernel: must be one of biharmonic, triharmonic, thin_plate, gaussian, multiquadric");
      s.rbf_options.kernel = *k;
    }
    for (const char* key : {"shape_mm", "smoothing"}) {
      if (!o.contains(key)) continue;
      if (!o[key].is_number()) throw Error(w + "rbf_options." + key + ": must be a number");
      (std::string(key) == "shape_mm" ? s.rbf_options.shape_mm : s.rbf_options.smoothing) = o[key].get<double>();
    }
    std::string why;
    if (!s.rbf_options.IsValid(&why)) throw Error(w + "rbf_options: " + why);
  }
  if (j.contains("rbf") && !j["rbf"].is_null()) s.rbf = Rbf3d::FromJson(j["rbf"], w + "rbf");
  if (j.contains("ik") && !j["ik"].is_null()) s.ik = IkOptions::FromJson(j["ik"], w + "ik");
  if (j.contains("mode") && !j["mode"].is_null()) {
    const auto m = j["mode"].is_string() ? ParseDeformMode(j["mode"].get<std::string>()) : std::nullopt;
    if (!m) throw Error(w + "mode: must be \"geometric\" or \"physical\"");
    s.mode = *m;
  }
  if (j.contains("corrective") && !j["corrective"].is_null()) {
    const json& c = j["corrective"];
    if (!c.is_object()) throw Error(w + "corrective: must be an object");
    if (c.contains("kind")) {
      const auto k = c["kind"].is_string() ? ParseCorrectiveKind(c["kind"].get<std::string>()) : std::nullopt;
      if (!k) throw Error(w + "corrective.kind: must be \"none\" or \"surface\"");
      s.corrective.kind = *k;
    }
    for (const char* key : {"radius_mm", "regularisation", "bound_factor"}) {
      if (!c.contains(key)) continue;
      if (!c[key].is_number()) throw Error(w + "corrective." + key + ": must be a number");
      const double v = c[key].get<double>();
      const std::string k(key);
      (k == "radius_mm"        ? s.corrective.radius_mm
       : k == "regularisation" ? s.corrective.regularisation
                               : s.corrective.bound_factor) = v;
    }
    // Session 5 (issue 12): the muscles' trust; a setup written before keeps the defaults.
    for (const char* key : {"min_muscle_weight", "trust_full_below", "trust_none_above"}) {
      if (!c.contains(key)) continue;
      if (!c[key].is_number()) throw Error(w + "corrective." + key + ": must be a number");
      const double v = c[key].get<double>();
      const std::string k(key);
      (k == "min_muscle_weight"  ? s.corrective.min_muscle_weight
       : k == "trust_full_below" ? s.corrective.trust_full_below
                                 : s.corrective.trust_none_above) = v;
    }
    // Session 7: the thin plate's share of the untrusted motion; a setup written before keeps the default.
    if (c.contains("plate_share")) {
      if (!c["plate_share"].is_number()) throw Error(w + "corrective.plate_share: must be a number");
      s.corrective.plate_share = c["plate_share"].get<double>();
    }
    if (c.contains("to_measured_targets")) {
      if (!c["to_measured_targets"].is_boolean())
        throw Error(w + "corrective.to_measured_targets: must be true or false");
      s.corrective.to_measured_targets = c["to_measured_targets"].get<bool>();
    }
    std::string why;
    if (!s.corrective.IsValid(&why)) throw Error(w + "corrective: " + why);
  }
  return s;
}

void SaveSetup(const SetupFile& setup, const std::string& path) {
  const std::string text = SetupToJson(setup).dump(2) + "\n";
  WriteFileAtomically(path, text);
}

SetupFile LoadSetup(const std::string& path) { return SetupFromJson(ReadJsonFile(path, "setup file"), path); }

std::string ResolveSetupPath(const std::string& setup_path, const std::string& relative) {
  namespace fs = std::filesystem;
  if (relative.empty() || fs::path(relative).is_absolute()) return relative;
  return (fs::path(setup_path).parent_path() / relative).lexically_normal().string();
}

}  // namespace facecap::perform
