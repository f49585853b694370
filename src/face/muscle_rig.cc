#include "facecap/face/muscle_rig.h"

#include <Eigen/Geometry>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "facecap/core/error.h"
#include "facecap/core/file_io.h"
#include "facecap/core/json_file.h"

namespace facecap::face {
namespace {

constexpr double kDeg = 3.14159265358979323846 / 180.0;
using Json = nlohmann::ordered_json;

// Field readers: every error names where (file + muscle) and the field.
struct Reader {
  const Json& j;
  std::string where;

  const Json& Field(const char* key) const {
    if (!j.contains(key)) throw Error(where + ": missing field '" + key + "'");
    return j[key];
  }
  double Number(const char* key) const {
    const Json& v = Field(key);
    if (!v.is_number() || !std::isfinite(v.get<double>()))
      throw Error(where + ": field '" + key + "' must be a finite number");
    return v.get<double>();
  }
  double NumberOr(const char* key, double fallback) const { return j.contains(key) ? Number(key) : fallback; }
  Eigen::Vector3f Vec3(const char* key) const {
    const Json& v = Field(key);
    if (!v.is_array() || v.size() != 3) throw Error(where + ": field '" + key + "' must be [x, y, z]");
    Eigen::Vector3f out;
    for (int k = 0; k < 3; ++k) {
      if (!v[k].is_number() || !std::isfinite(v[k].get<double>()))
        throw Error(where + ": field '" + key + "' must hold 3 finite numbers");
      out[k] = v[k].get<float>();
    }
    return out;
  }
  std::pair<double, double> Range(const char* key) const {
    const Json& v = Field(key);
    if (!v.is_array() || v.size() != 2 || !v[0].is_number() || !v[1].is_number())
      throw Error(where + ": field '" + key + "' must be [min, max]");
    return {v[0].get<double>(), v[1].get<double>()};
  }
  std::string String(const char* key) const {
    const Json& v = Field(key);
    if (!v.is_string()) throw Error(where + ": field '" + key + "' must be a string");
    return v.get<std::string>();
  }
};

Json Arr(const Eigen::Vector3f& v) {
  auto r = [](float x) { return std::round(static_cast<double>(x) * 1e4) / 1e4; };
  return Json::array({r(v.x()), r(v.y()), r(v.z())});
}
double R4(double v) { return std::round(v * 1e4) / 1e4; }

}  // namespace

const char* MuscleMaskName(MuscleMask mask) {
  switch (mask) {
    case MuscleMask::kUpperLip: return "upper_lip";
    case MuscleMask::kLowerLip: return "lower_lip";
    case MuscleMask::kJaw: return "jaw";
    default: return "none";
  }
}

int MuscleRig::FindMuscle(const std::string& name) const {
  for (size_t i = 0; i < muscles.size(); ++i)
    if (muscles[i].name == name) return static_cast<int>(i);
  if (name == jaw.name) return DofCount() - 1;
  return -1;
}

void MuscleRig::Validate(const std::string& source) const {
  std::set<std::string> names;
  for (const Muscle& m : muscles) {
    const std::string where = source + ": muscle '" + m.name + "'";
    if (m.name.empty()) throw Error(source + ": a muscle has an empty 'name'");
    if (!names.insert(m.name).second) throw Error(where + ": duplicate muscle name");
    if (!(m.min_contraction <= m.max_contraction)) throw Error(where + ": field 'range' must have min <= max");
    if (m.type == MuscleType::kTranslate) {
      if ((m.insertion_mm - m.bone_mm).norm() < 1e-3f)
        throw Error(where + ": fields 'bone_mm' and 'insertion_mm' coincide (they give the glide's direction)");
      if (!(m.strength_mm >= 0 && m.strength_mm < 100))
        throw Error(where + ": field 'strength_mm' must be in [0, 100)");
      if (m.mask == MuscleMask::kNone)
        throw Error(where + ": a translate muscle needs a 'mask' (it would move the whole head)");
    } else if (m.type == MuscleType::kJawArc) {
      if (!(m.arc_angle_rad > 0 && m.arc_angle_rad <= 1.0))
        throw Error(where + ": field 'angle_deg' must be in (0, 57.3] deg");
      if (!(m.falloff_end_mm > 0 && m.falloff_end_mm < 200))
        throw Error(where + ": field 'falloff_end_mm' must be in (0, 200) mm");
      if (m.mask == MuscleMask::kNone || m.mask == MuscleMask::kUpperLip)
        throw Error(where + ": a jaw arc needs a 'mask' on the jaw's side (\"lower_lip\" or \"jaw\")");
      if (m.min_contraction < 0.0 || m.max_contraction > 1.0)
        throw Error(where + ": field 'range' must lie within [0, 1] for a jaw arc");
    } else if (m.type == MuscleType::kLinear) {
      if ((m.insertion_mm - m.bone_mm).norm() < 1e-3f)
        throw Error(where + ": fields 'bone_mm' and 'insertion_mm' coincide");
      if (!(m.zone_half_angle_rad > 0 && m.zone_half_angle_rad < 3.14159265358979323846))
        throw Error(where + ": field 'zone_half_angle_deg' must be in (0, 180)");
      if (!(m.falloff_start_mm > 0 && m.falloff_end_mm > m.falloff_start_mm))
        throw Error(where + ": fields 'falloff_start_mm' and 'falloff_end_mm' need 0 < start < end");
      if (!(m.strength_mm >= 0 && m.strength_mm < 100))
        throw Error(where + ": field 'strength_mm' must be in [0, 100)");
      if (!(m.sheet_half_width_mm >= 0 && m.sheet_half_width_mm < 200))
        throw Error(where + ": field 'sheet_half_width_mm' must be in [0, 200) mm");
      if (m.IsSheet()) {
        const Eigen::Vector3f fibre = (m.insertion_mm - m.bone_mm).normalized();
        // Not parallel to the fibres (the model uses its part orthogonal to them, so moving the bone
        // or the insertion, as the actor fit does, keeps the sheet valid).
        if (!m.sheet_normal.allFinite() || std::abs(m.sheet_normal.norm() - 1) > 1e-3f ||
            std::abs(m.sheet_normal.dot(fibre)) > 0.99f)
          throw Error(where + ": field 'sheet_normal' must be a unit vector not parallel to bone -> insertion");
        if (!(m.sheet_depth_mm > 0 && m.sheet_depth_mm < 200))
          throw Error(where + ": field 'sheet_depth_mm' must be in (0, 200) mm");
        if (!(m.bulge >= 0 && m.bulge <= 2)) throw Error(where + ": field 'bulge' must be in [0, 2]");
        if (!(m.origin_slide >= 0 && m.origin_slide <= 1))
          throw Error(where + ": field 'origin_slide' must be in [0, 1]");
      }
    } else {
      if (!(m.semi_axes_mm.minCoeff() > 0)) throw Error(where + ": field 'semi_axes_mm' must be positive");
      if (std::abs(m.major_axis.norm() - 1) > 1e-3f || std::abs(m.minor_axis.norm() - 1) > 1e-3f ||
          std::abs(m.major_axis.dot(m.minor_axis)) > 1e-3f)
        throw Error(where + ": fields 'major_axis' and 'minor_axis' must be orthogonal, non-zero");
      if (!(m.squeeze >= 0 && m.squeeze <= 0.95)) throw Error(where + ": field 'squeeze' must be in [0, 0.95]");
      if (!(std::abs(m.SqueezeMinor()) <= 0.95))
        throw Error(where + ": field 'squeeze_minor' must be in [-0.95, 0.95]");
      if (!(std::abs(m.pucker_mm) < 50)) throw Error(where + ": field 'pucker_mm' must be below 50");
      if (m.min_contraction < -1.0 || m.max_contraction > 1.0)
        throw Error(where + ": field 'range' must lie within [-1, 1] for a sphincter");
    }
  }
  const std::string where = source + ": jaw";
  if (names.count(jaw.name)) throw Error(where + ": name '" + jaw.name + "' is also a muscle's name");
  if (std::abs(jaw.axis.norm() - 1) > 1e-3f) throw Error(where + ": field 'axis' must be non-zero");
  if (!(jaw.min_angle_rad <= jaw.max_angle_rad) || std::abs(jaw.min_angle_rad) > 1.0 ||
      std::abs(jaw.max_angle_rad) > 1.0)
    throw Error(where + ": field 'range_deg' must have min <= max, both within +-57 deg");
  if (std::abs(jaw.neck_normal.norm() - 1) > 1e-3f) throw Error(where + ": field 'neck_normal' must be non-zero");
  if (!(jaw.mouth_half_width_mm >= 0)) throw Error(where + ": field 'mouth_half_width_mm' must be >= 0");
  if (!(jaw.neck_fade_mm >= 0) || !std::isfinite(jaw.neck_fade_mm))
    throw Error(where + ": field 'neck_fade_mm' must be >= 0");
  if (!jaw.slide_mm_per_rad.allFinite() || jaw.slide_mm_per_rad.norm() > 100.0f)
    throw Error(where + ": field 'slide_mm_per_rad' must be finite and at most 100 mm/rad");
  if (!(jaw.corner_blend_mm >= 0) || !(jaw.corner_blend_mm <= 100))
    throw Error(where + ": field 'corner_blend_mm' must be within 0..100 mm");
  if (!(jaw.corner_weight >= 0) || !(jaw.corner_weight <= 1))
    throw Error(where + ": field 'corner_weight' must be within 0..1");
  if (!(jaw.corner_radius_mm >= 0) || !(jaw.corner_radius_mm <= 100))
    throw Error(where + ": field 'corner_radius_mm' must be within 0..100 mm");
  if (!jaw.corner_l_mm.allFinite() || !jaw.corner_r_mm.allFinite())
    throw Error(where + ": fields 'corner_l_mm', 'corner_r_mm' must be finite");
  if (!(jaw.slit_blend_mm > 0) || !(jaw.blend_growth >= 0) || !(jaw.neck_blend_mm > 0))
    throw Error(where + ": fields 'slit_blend_mm', 'neck_blend_mm' must be > 0, 'blend_growth' >= 0");
  const Eigen::Vector3f to_mouth = jaw.mouth_centre_mm - jaw.hinge_mm;
  if (jaw.axis.cross(to_mouth).norm() < 1e-3f * std::max(1.0f, to_mouth.norm()))
    throw Error(where + ": field 'mouth_centre_mm' lies on the hinge axis");
  for (const StaticSphere& s : static_spheres)
    if (!(s.radius_mm > 0)) throw Error(source + ": static sphere '" + s.name + "': field 'radius_mm' must be > 0");
}

namespace {

MuscleRig MuscleRigFromJson(const Json& j, const std::string& source) {
  if (!j.is_object()) throw Error(source + ": the rig must be a JSON object");
  if (j.contains("units") && j["units"] != "mm") throw Error(source + ": field 'units' must be \"mm\"");
  MuscleRig rig;
  rig.name = j.value("name", "");
  if (!j.contains("muscles") || !j["muscles"].is_array()) throw Error(source + ": missing array 'muscles'");
  int index = 0;
  for (const Json& mj : j["muscles"]) {
    if (!mj.is_object()) throw Error(source + ": muscle #" + std::to_string(index) + " is not an object");
    const std::string label =
        mj.contains("name") && mj["name"].is_string() ? mj["name"].get<std::string>() : "#" + std::to_string(index);
    Reader r{mj, source + ": muscle '" + label + "'"};
    Muscle m;
    m.name = r.String("name");
    const std::string type = r.String("type");
    const auto range = r.Range("range");
    m.min_contraction = range.first;
    m.max_contraction = range.second;
    if (mj.contains("mask")) {
      const std::string mask = r.String("mask");
      if (mask == "none")
        m.mask = MuscleMask::kNone;
      else if (mask == "upper_lip")
        m.mask = MuscleMask::kUpperLip;
      else if (mask == "lower_lip")
        m.mask = MuscleMask::kLowerLip;
      else if (mask == "jaw")
        m.mask = MuscleMask::kJaw;
      else
        throw Error(r.where + ": field 'mask' must be \"none\", \"upper_lip\", \"lower_lip\" or \"jaw\", not \"" +
                    mask + "\"");
    }
    if (type == "jaw_arc") {
      m.type = MuscleType::kJawArc;
      m.arc_angle_rad = r.Number("angle_deg") * kDeg;
      m.falloff_end_mm = r.Number("falloff_end_mm");
    } else if (type == "translate") {
      m.type = MuscleType::kTranslate;
      m.bone_mm = r.Vec3("bone_mm");
      m.insertion_mm = r.Vec3("insertion_mm");
      m.strength_mm = r.Number("strength_mm");
    } else if (type == "linear") {
      m.type = MuscleType::kLinear;
      m.bone_mm = r.Vec3("bone_mm");
      m.insertion_mm = r.Vec3("insertion_mm");
      m.zone_half_angle_rad = r.Number("zone_half_angle_deg") * kDeg;
      m.falloff_start_mm = r.Number("falloff_start_mm");
      m.falloff_end_mm = r.Number("falloff_end_mm");
      m.strength_mm = r.Number("strength_mm");
      m.sheet_half_width_mm = r.NumberOr("sheet_half_width_mm", 0.0);
      if (m.sheet_half_width_mm != 0.0) {
        // The normal is made orthogonal to the fibres (as the sphincter's minor axis is to its major).
        const Eigen::Vector3f normal = r.Vec3("sheet_normal");
        const Eigen::Vector3f fibre = (m.insertion_mm - m.bone_mm).normalized();
        const Eigen::Vector3f ortho = normal - normal.dot(fibre) * fibre;
        if (!fibre.allFinite() || ortho.norm() < 1e-3f * std::max(1.0f, normal.norm()))
          throw Error(r.where + ": field 'sheet_normal' must not be parallel to bone -> insertion");
        m.sheet_normal = ortho.normalized();
        m.sheet_depth_mm = r.NumberOr("sheet_depth_mm", m.sheet_depth_mm);
        m.bulge = r.NumberOr("bulge", 0.0);
        m.origin_slide = r.NumberOr("origin_slide", 0.0);
      }
    } else if (type == "sphincter") {
      m.type = MuscleType::kSphincter;
      m.centre_mm = r.Vec3("centre_mm");
      m.semi_axes_mm = r.Vec3("semi_axes_mm");
      const Eigen::Vector3f major = r.Vec3("major_axis"), minor = r.Vec3("minor_axis");
      if (major.norm() < 1e-6f) throw Error(r.where + ": field 'major_axis' must be non-zero");
      m.major_axis = major.normalized();
      const Eigen::Vector3f minor_ortho = minor - minor.dot(m.major_axis) * m.major_axis;
      if (minor_ortho.norm() < 1e-3f * std::max(1.0f, minor.norm()))
        throw Error(r.where + ": field 'minor_axis' must not be parallel to 'major_axis'");
      m.minor_axis = minor_ortho.normalized();
      m.squeeze = r.Number("squeeze");
      m.pucker_mm = r.NumberOr("pucker_mm", 0.0);
      if (mj.contains("squeeze_minor")) m.squeeze_minor = r.Number("squeeze_minor");
    } else {
      throw Error(r.where + ": field 'type' must be \"linear\", \"sphincter\", \"translate\" or \"jaw_arc\", not \"" +
                  type + "\"");
    }
    rig.muscles.push_back(m);
    ++index;
  }
  if (!j.contains("jaw") || !j["jaw"].is_object()) throw Error(source + ": missing object 'jaw'");
  {
    Reader r{j["jaw"], source + ": jaw"};
    Jaw& jaw = rig.jaw;
    jaw.name = j["jaw"].value("name", "jaw");
    jaw.hinge_mm = r.Vec3("hinge_mm");
    const Eigen::Vector3f axis = r.Vec3("axis");
    if (axis.norm() < 1e-6f) throw Error(r.where + ": field 'axis' must be non-zero");
    jaw.axis = axis.normalized();
    const auto range = r.Range("range_deg");
    jaw.min_angle_rad = range.first * kDeg;
    jaw.max_angle_rad = range.second * kDeg;
    jaw.mouth_centre_mm = r.Vec3("mouth_centre_mm");
    jaw.mouth_half_width_mm = r.NumberOr("mouth_half_width_mm", 0.0);
    jaw.slit_blend_mm = r.Number("slit_blend_mm");
    jaw.blend_growth = r.Number("blend_growth");
    jaw.corner_blend_mm = r.NumberOr("corner_blend_mm", 0.0);
    jaw.corner_radius_mm = r.NumberOr("corner_radius_mm", 0.0);
    if (jaw.corner_radius_mm != 0.0) {
      jaw.corner_weight = r.Number("corner_weight");
      jaw.corner_l_mm = r.Vec3("corner_l_mm");
      jaw.corner_r_mm = r.Vec3("corner_r_mm");
    }
    jaw.neck_point_mm = r.Vec3("neck_point_mm");
    const Eigen::Vector3f nn = r.Vec3("neck_normal");
    if (nn.norm() < 1e-6f) throw Error(r.where + ": field 'neck_normal' must be non-zero");
    jaw.neck_normal = nn.normalized();
    jaw.neck_blend_mm = r.Number("neck_blend_mm");
    jaw.neck_fade_mm = r.NumberOr("neck_fade_mm", 0.0);
    if (j["jaw"].contains("slide_mm_per_rad")) jaw.slide_mm_per_rad = r.Vec3("slide_mm_per_rad");
  }
  if (j.contains("static_spheres")) {
    if (!j["static_spheres"].is_array()) throw Error(source + ": field 'static_spheres' must be an array");
    for (const Json& sj : j["static_spheres"]) {
      Reader r{sj, source + ": static sphere '" + sj.value("name", std::string("?")) + "'"};
      StaticSphere s;
      s.name = r.String("name");
      s.centre_mm = r.Vec3("centre_mm");
      s.radius_mm = r.Number("radius_mm");
      rig.static_spheres.push_back(s);
    }
  }
  rig.Validate(source);
  return rig;
}

}  // namespace

MuscleRig MuscleRigFromJsonText(const std::string& text, const std::string& source) {
  return MuscleRigFromJson(ParseJsonText(text, source), source);
}

MuscleRig LoadMuscleRig(const std::string& path) { return MuscleRigFromJson(ReadJsonFile(path, "muscle rig"), path); }

std::string MuscleRigToJsonText(const MuscleRig& rig) {
  Json j;
  j["name"] = rig.name;
  j["units"] = "mm";
  j["muscles"] = Json::array();
  for (const Muscle& m : rig.muscles) {
    Json mj;
    mj["name"] = m.name;
    mj["type"] = m.type == MuscleType::kLinear      ? "linear"
                 : m.type == MuscleType::kSphincter ? "sphincter"
                 : m.type == MuscleType::kJawArc    ? "jaw_arc"
                                                    : "translate";
    mj["range"] = Json::array({R4(m.min_contraction), R4(m.max_contraction)});
    if (m.mask != MuscleMask::kNone) mj["mask"] = MuscleMaskName(m.mask);
    if (m.type == MuscleType::kJawArc) {
      mj["angle_deg"] = R4(m.arc_angle_rad / kDeg);
      mj["falloff_end_mm"] = R4(m.falloff_end_mm);
    } else if (m.type == MuscleType::kTranslate) {
      mj["bone_mm"] = Arr(m.bone_mm);
      mj["insertion_mm"] = Arr(m.insertion_mm);
      mj["strength_mm"] = R4(m.strength_mm);
    } else if (m.type == MuscleType::kLinear) {
      mj["bone_mm"] = Arr(m.bone_mm);
      mj["insertion_mm"] = Arr(m.insertion_mm);
      mj["zone_half_angle_deg"] = R4(m.zone_half_angle_rad / kDeg);
      mj["falloff_start_mm"] = R4(m.falloff_start_mm);
      mj["falloff_end_mm"] = R4(m.falloff_end_mm);
      mj["strength_mm"] = R4(m.strength_mm);
      if (m.IsSheet()) {
        mj["sheet_half_width_mm"] = R4(m.sheet_half_width_mm);
        mj["sheet_normal"] = Arr(m.sheet_normal);
        mj["sheet_depth_mm"] = R4(m.sheet_depth_mm);
        mj["bulge"] = R4(m.bulge);
        if (m.origin_slide > 0) mj["origin_slide"] = R4(m.origin_slide);
      }
    } else {
      mj["centre_mm"] = Arr(m.centre_mm);
      mj["semi_axes_mm"] = Arr(m.semi_axes_mm);
      mj["major_axis"] = Arr(m.major_axis);
      mj["minor_axis"] = Arr(m.minor_axis);
      mj["squeeze"] = R4(m.squeeze);
      mj["pucker_mm"] = R4(m.pucker_mm);
      if (m.squeeze_minor == m.squeeze_minor) mj["squeeze_minor"] = R4(m.squeeze_minor);
    }
    j["muscles"].push_back(mj);
  }
  const Jaw& jaw = rig.jaw;
  j["jaw"] = {{"name", jaw.name},
              {"hinge_mm", Arr(jaw.hinge_mm)},
              {"axis", Arr(jaw.axis)},
              {"range_deg", Json::array({R4(jaw.min_angle_rad / kDeg), R4(jaw.max_angle_rad / kDeg)})},
              {"mouth_centre_mm", Arr(jaw.mouth_centre_mm)},
              {"mouth_half_width_mm", R4(jaw.mouth_half_width_mm)},
              {"slit_blend_mm", R4(jaw.slit_blend_mm)},
              {"blend_growth", R4(jaw.blend_growth)},
              {"corner_blend_mm", R4(jaw.corner_blend_mm)},
              {"neck_point_mm", Arr(jaw.neck_point_mm)},
              {"neck_normal", Arr(jaw.neck_normal)},
              {"neck_blend_mm", R4(jaw.neck_blend_mm)},
              {"neck_fade_mm", R4(jaw.neck_fade_mm)},
              {"slide_mm_per_rad", Arr(jaw.slide_mm_per_rad)}};
  if (jaw.corner_radius_mm > 0) {
    j["jaw"]["corner_radius_mm"] = R4(jaw.corner_radius_mm);
    j["jaw"]["corner_weight"] = R4(jaw.corner_weight);
    j["jaw"]["corner_l_mm"] = Arr(jaw.corner_l_mm);
    j["jaw"]["corner_r_mm"] = Arr(jaw.corner_r_mm);
  }
  j["static_spheres"] = Json::array();
  for (const StaticSphere& s : rig.static_spheres)
    j["static_spheres"].push_back({{"name", s.name}, {"centre_mm", Arr(s.centre_mm)}, {"radius_mm", R4(s.radius_mm)}});
  return j.dump(2) + "\n";
}

void SaveMuscleRig(const MuscleRig& rig, const std::string& path) {
  rig.Validate(path);
  WriteFileAtomically(path, MuscleRigToJsonText(rig));
}

MuscleRig WarpRig(const MuscleRig& rig, const std::function<Eigen::Vector3f(const Eigen::Vector3f&)>& warp) {
  MuscleRig out = rig;
  // The mouth's width before and after, for lengths measured about the slit (a jaw arc's reach).
  const float mouth_scale =
      rig.jaw.mouth_half_width_mm > 0
          ? (warp(rig.jaw.mouth_centre_mm + static_cast<float>(rig.jaw.mouth_half_width_mm) * rig.jaw.axis) -
             warp(rig.jaw.mouth_centre_mm))
                    .norm() /
                static_cast<float>(rig.jaw.mouth_half_width_mm)
          : 1.0f;
  for (Muscle& m : out.muscles) {
    if (m.type == MuscleType::kJawArc) {
      m.falloff_end_mm *= mouth_scale;  // the angle is kept
    } else if (m.type == MuscleType::kLinear || m.type == MuscleType::kTranslate) {
      const Muscle before = m;
      const float old_length = (m.insertion_mm - m.bone_mm).norm();
      m.bone_mm = warp(m.bone_mm);
      m.insertion_mm = warp(m.insertion_mm);
      const double scale = (m.insertion_mm - m.bone_mm).norm() / std::max(old_length, 1e-6f);
      m.falloff_start_mm *= scale;
      m.falloff_end_mm *= scale;
      m.strength_mm *= scale;
      if (m.IsSheet()) {
        // The band's width and normal from warped points at the insertion (across and out).
        const Eigen::Vector3f fibre = (before.insertion_mm - before.bone_mm).normalized();
        const Eigen::Vector3f across = fibre.cross(before.sheet_normal).normalized();
        const Eigen::Vector3f new_fibre = (m.insertion_mm - m.bone_mm).normalized();
        const Eigen::Vector3f w =
            warp(before.insertion_mm + static_cast<float>(before.sheet_half_width_mm) * across) - m.insertion_mm;
        const Eigen::Vector3f out = warp(before.insertion_mm + 10.0f * before.sheet_normal) - m.insertion_mm;
        const Eigen::Vector3f normal = out - out.dot(new_fibre) * new_fibre;
        m.sheet_half_width_mm = (w - w.dot(new_fibre) * new_fibre).norm();
        m.sheet_normal = normal.normalized();
        m.sheet_depth_mm *= out.norm() / 10.0;
      }
    } else {
      const Eigen::Vector3f third = m.major_axis.cross(m.minor_axis);
      const Eigen::Vector3f c = warp(m.centre_mm);
      const Eigen::Vector3f a = warp(m.centre_mm + m.semi_axes_mm.x() * m.major_axis) - c;
      const Eigen::Vector3f b = warp(m.centre_mm + m.semi_axes_mm.y() * m.minor_axis) - c;
      const Eigen::Vector3f t = warp(m.centre_mm + m.semi_axes_mm.z() * third) - c;
      m.pucker_mm *= t.norm() / m.semi_axes_mm.z();
      m.centre_mm = c;
      m.major_axis = a.normalized();
      m.minor_axis = (b - b.dot(m.major_axis) * m.major_axis).normalized();
      m.semi_axes_mm = Eigen::Vector3f(a.norm(), b.norm(), t.norm());
    }
  }
  Jaw& jaw = out.jaw;
  const Eigen::Vector3f hinge = warp(jaw.hinge_mm), axis_end = warp(jaw.hinge_mm + 50.0f * jaw.axis);
  const Eigen::Vector3f neck = warp(jaw.neck_point_mm), neck_end = warp(jaw.neck_point_mm + 20.0f * jaw.neck_normal);
  jaw.hinge_mm = hinge;
  jaw.axis = (axis_end - hinge).normalized();
  const Eigen::Vector3f mouth = warp(jaw.mouth_centre_mm);
  jaw.mouth_half_width_mm =
      (warp(jaw.mouth_centre_mm + static_cast<float>(jaw.mouth_half_width_mm) * rig.jaw.axis) - mouth).norm();
  if (rig.jaw.mouth_half_width_mm > 0)
    jaw.corner_blend_mm = rig.jaw.corner_blend_mm * (jaw.mouth_half_width_mm / rig.jaw.mouth_half_width_mm);
  if (rig.jaw.mouth_half_width_mm > 0)
    jaw.corner_radius_mm = rig.jaw.corner_radius_mm * (jaw.mouth_half_width_mm / rig.jaw.mouth_half_width_mm);
  jaw.corner_l_mm = warp(rig.jaw.corner_l_mm);
  jaw.corner_r_mm = warp(rig.jaw.corner_r_mm);
  jaw.mouth_centre_mm = mouth;
  jaw.neck_point_mm = neck;
  jaw.neck_normal = (neck_end - neck).normalized();
  // The slide is a direction and a length at the hinge; the fade length scales like the neck's.
  jaw.slide_mm_per_rad = warp(rig.jaw.hinge_mm + rig.jaw.slide_mm_per_rad) - hinge;
  jaw.neck_fade_mm = rig.jaw.neck_fade_mm * ((neck_end - neck).norm() / 20.0f);
  for (StaticSphere& s : out.static_spheres) {
    const Eigen::Vector3f c = warp(s.centre_mm);
    const float r = (warp(s.centre_mm + Eigen::Vector3f(static_cast<float>(s.radius_mm), 0, 0)) - c).norm();
    s.centre_mm = c;
    s.radius_mm = r;
  }
  return out;
}

}  // namespace facecap::face
