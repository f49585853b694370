#include "app/studio/face_step.h"

#include <imgui.h>

#include <algorithm>
#include <cmath>

#include "app/studio/studio_state.h"
#include "app/studio/widgets.h"
#include "facecap/core/error.h"
#include "facecap/face/muscle_rig.h"

namespace facecap::app {
namespace {

using namespace widgets;
const Eigen::Vector4f kLinearColour(0.95f, 0.35f, 0.30f, 1.f);
const Eigen::Vector4f kSphincterColour(0.35f, 0.75f, 1.f, 1.f);
const Eigen::Vector4f kHighlight(1.f, 0.9f, 0.2f, 1.f);
constexpr EnumChoice<perform::DeformMode> kModes[] = {{perform::DeformMode::kGeometric, "Geometric"},
                                                      {perform::DeformMode::kPhysical, "Physical (layered skin)"}};

// Rebuilds the face model from an edited rig.
void SubmitEdit(Studio& studio, const face::MuscleRig& rig) {
  studio.face_step.build_job = studio.session.EditRig(rig);
}

void DrawMuscleOverlay(Studio& studio, OverlayRenderer& overlay) {
  const FaceStepState& f = studio.face_step;
  const face::FaceModel* model = studio.session.face().model.get();
  if (!model || !f.show_muscles) return;
  const face::MuscleRig& rig = model->rig();
  const int hovered = f.hovered_dof >= 0 ? f.hovered_dof : f.surface_hovered_dof;
  for (int m = 0; m < static_cast<int>(rig.muscles.size()); ++m) {
    const face::Muscle& muscle = rig.muscles[m];
    const bool hot = m == hovered || m == f.selected_muscle;
    if (muscle.type == face::MuscleType::kLinear) {
      const Eigen::Vector4f c = hot ? kHighlight : kLinearColour;
      const Eigen::Vector3f axis = (muscle.insertion_mm - muscle.bone_mm);
      overlay.Line(muscle.bone_mm, muscle.insertion_mm, c);
      overlay.Point(muscle.bone_mm, c, 7.f);
      // Arrow head at the insertion, and the angular zone's edges out to the fall-off end.
      const Eigen::Vector3f dir = axis.normalized();
      Eigen::Vector3f side = dir.cross(Eigen::Vector3f::UnitZ());
      if (side.norm() < 1e-3f) side = dir.cross(Eigen::Vector3f::UnitY());
      side.normalize();
      overlay.Line(muscle.insertion_mm, muscle.insertion_mm - 4.f * dir + 2.5f * side, c);
      overlay.Line(muscle.insertion_mm, muscle.insertion_mm - 4.f * dir - 2.5f * side, c);
      if (hot) {
        const float reach = static_cast<float>(muscle.falloff_end_mm);
        for (float sign : {-1.f, 1.f}) {
          const Eigen::Vector3f edge =
              Eigen::AngleAxisf(sign * static_cast<float>(muscle.zone_half_angle_rad), dir.cross(side).normalized()) *
              dir;
          overlay.Line(muscle.bone_mm, muscle.bone_mm + reach * edge, Eigen::Vector4f(c[0], c[1], c[2], 0.5f));
        }
      }
    } else if (muscle.type == face::MuscleType::kSphincter) {  // glides and jaw arcs: their vertices when hovered
      const Eigen::Vector4f c = hot ? kHighlight : kSphincterColour;
      const Eigen::Vector3f a = muscle.major_axis * muscle.semi_axes_mm.x();
      const Eigen::Vector3f b = muscle.minor_axis * muscle.semi_axes_mm.y();
      const int n = 48;
      for (int i = 0; i < n; ++i) {
        const float t0 = 2.f * static_cast<float>(M_PI) * i / n, t1 = 2.f * static_cast<float>(M_PI) * (i + 1) / n;
        overlay.Line(muscle.centre_mm + std::cos(t0) * a + std::sin(t0) * b,
                     muscle.centre_mm + std::cos(t1) * a + std::sin(t1) * b, c);
      }
      overlay.Point(muscle.centre_mm, c, 6.f);
    }
  }
  // The jaw hinge axis.
  const face::Jaw& jaw = rig.jaw;
  const bool jaw_hot = hovered == model->JawDof();
  overlay.Line(jaw.hinge_mm - 60.f * jaw.axis, jaw.hinge_mm + 60.f * jaw.axis,
               jaw_hot ? kHighlight : Eigen::Vector4f(0.6f, 0.9f, 0.5f, 0.9f));
  // Vertices the hovered DOF moves.
  if (hovered >= 0 && hovered < model->JawDof()) {
    for (int v : model->AffectedVertices(hovered))
      overlay.Point(studio.face.positions_mm[v], Eigen::Vector4f(1.f, 0.85f, 0.2f, 0.55f), 3.f);
  } else if (jaw_hot) {
    const auto& w = model->JawWeights();
    for (size_t v = 0; v < w.size(); v += 3)
      if (w[v] > 0.05f) overlay.Point(studio.face.positions_mm[v], Eigen::Vector4f(0.6f, 0.9f, 0.5f, 0.6f * w[v]), 3.f);
  }
}

// Moves the selected muscle's point to a clicked surface point (bones sit 8 mm under the skin).
void MoveSelectedPoint(Studio& studio, const PickHit& hit) {
  FaceStepState& f = studio.face_step;
  const face::FaceModel* model = studio.session.face().model.get();
  if (!model || f.selected_muscle < 0) return;
  face::MuscleRig rig = model->rig();
  face::Muscle& m = rig.muscles[f.selected_muscle];
  const Eigen::Vector3f normal = studio.face.normals[hit.vertex];
  switch (f.edit_point) {
    case MusclePoint::kBone: m.bone_mm = hit.point_mm - 8.f * normal; break;
    case MusclePoint::kInsertion: m.insertion_mm = hit.point_mm; break;
    case MusclePoint::kCentre: m.centre_mm = hit.point_mm - 2.f * normal; break;
  }
  try {
    rig.Validate("edited rig");
  } catch (const Error& e) {
    studio.log.Warning(std::string("that point is not accepted: ") + e.what());
    return;
  }
  SubmitEdit(studio, rig);
}

void DrawEditor(Studio& studio) {
  FaceStepState& f = studio.face_step;
  const face::MuscleRig& rig = studio.session.face().model->rig();
  std::vector<const char*> names;
  for (const auto& m : rig.muscles) names.push_back(m.name.c_str());
  ImGui::SetNextItemWidth(-1);
  ImGui::Combo("##muscle", &f.selected_muscle, names.data(), static_cast<int>(names.size()));
  if (f.selected_muscle < 0 || f.selected_muscle >= static_cast<int>(rig.muscles.size())) return;
  const face::Muscle& m = rig.muscles[f.selected_muscle];
  ImGui::Checkbox("Click the surface to move", &f.editing);
  Tip("While on, a click on the face moves the chosen point of this muscle");
  if (m.type == face::MuscleType::kLinear) {
    if (f.edit_point == MusclePoint::kCentre) f.edit_point = MusclePoint::kInsertion;
    static constexpr EnumChoice<MusclePoint> kPoints[] = {{MusclePoint::kBone, "Bone"},
                                                          {MusclePoint::kInsertion, "Insertion"}};
    EnumRadios(&f.edit_point, kPoints);
    ImGui::TextDisabled("bone (%.0f, %.0f, %.0f)  insertion (%.0f, %.0f, %.0f) mm", m.bone_mm.x(), m.bone_mm.y(),
                        m.bone_mm.z(), m.insertion_mm.x(), m.insertion_mm.y(), m.insertion_mm.z());
  } else if (m.type == face::MuscleType::kJawArc || m.type == face::MuscleType::kTranslate) {
    f.editing = false;  // no point of its own to move: it acts through the jaw (docs/face.md)
    if (m.type == face::MuscleType::kJawArc)
      ImGui::TextDisabled("jaw arc: %.0f deg back up the jaw's arc, fading over %.0f mm from the slit",
                          m.arc_angle_rad * 180.0 / M_PI, m.falloff_end_mm);
    else
      ImGui::TextDisabled("glide of the jaw: %.0f mm", m.strength_mm);
  } else {
    f.edit_point = MusclePoint::kCentre;
    ImGui::TextDisabled("centre (%.0f, %.0f, %.0f) mm, semi-axes %.0f x %.0f x %.0f mm", m.centre_mm.x(),
                        m.centre_mm.y(), m.centre_mm.z(), m.semi_axes_mm.x(), m.semi_axes_mm.y(), m.semi_axes_mm.z());
  }
  if (ImGui::Button("Duplicate")) {
    face::MuscleRig edited = rig;
    face::Muscle copy = m;
    copy.name = m.name + "_copy";
    edited.muscles.push_back(copy);
    SubmitEdit(studio, edited);
  }
  ImGui::SameLine();
  if (ImGui::Button("Remove") && rig.muscles.size() > 1) {
    face::MuscleRig edited = rig;
    edited.muscles.erase(edited.muscles.begin() + f.selected_muscle);
    f.selected_muscle = -1;
    SubmitEdit(studio, edited);
  }
  ImGui::SameLine();
  if (ImGui::Button("Save rig")) studio.session.SaveRig();
  if (studio.session.face().rig_edited)
    ImGui::TextColored(kWarn, "unsaved changes: %s", studio.session.face().rig_path.c_str());
}

}  // namespace

void DrawFaceStep(Studio& studio) {
  DrawMeshSection(studio);
  FaceStepState& f = studio.face_step;
  session::Session& session = studio.session;
  const face::FaceModel* model = session.face().model.get();
  ImGui::Separator();
  if (!model) {
    if (f.build_job.running()) {
      ImGui::TextDisabled("Building the muscle rig...");
    } else if (!session.face().mesh_path.empty()) {
      ImGui::TextWrapped("No muscle rig for this mesh (%s). The Map step carries the default rig onto it.",
                         session::RigPathForMesh(session.face().mesh_path).c_str());
    }
    return;
  }
  f.hovered_dof = -1;
  Title("Muscles");
  perform::DeformMode mode = session.ik().mode;
  if (EnumRadios(&mode, kModes)) session.SetDeformMode(mode);
  ImGui::Checkbox("Show muscles", &f.show_muscles);
  Tip("Linear muscles as red arrows (bone to insertion), sphincters as blue ellipses,\n"
      "the jaw axis in green. Hover a slider or the face to see what a muscle moves;\n"
      "right-click a slider to select the muscle for the editor.");

  const auto& expressions = session.face().expressions;
  std::vector<double> dofs = session.pose().dofs;
  if (!expressions.empty()) {
    f.expression = std::clamp(f.expression, 0, static_cast<int>(expressions.size()) - 1);
    for (int e = 0; e < static_cast<int>(expressions.size()); ++e) {
      if (e % 3 != 0) ImGui::SameLine();
      if (ImGui::Button(expressions[e].name.c_str(), ImVec2(100, 0))) {
        f.expression = e;
        session.ShowExpression(expressions[e].name, f.intensity);
      }
    }
    ImGui::SetNextItemWidth(160);
    if (ImGui::SliderFloat("Intensity", &f.intensity, 0.f, 1.f, "%.2f"))
      session.ShowExpression(expressions[f.expression].name, f.intensity);
    ImGui::SameLine();
    if (ImGui::Button("Reset")) session.ResetPose();  // the display's tissue snaps to rest too
    if (!dofs.empty()) {
      const auto estimate = face::EstimateExpression(model->rig(), expressions, dofs);
      ImGui::TextDisabled("Reads as %s (intensity %.2f, confidence %.0f%%)", estimate.name.c_str(), estimate.intensity,
                          100.0 * estimate.confidence);
    }
  }

  ImGui::BeginChild("dofs", ImVec2(0, ImGui::GetContentRegionAvail().y * 0.62f), true);
  for (int d = 0; d < model->DofCount() && d < static_cast<int>(dofs.size()); ++d) {
    float value = static_cast<float>(dofs[d]);
    const bool jaw = d == model->JawDof();
    if (jaw) value = static_cast<float>(dofs[d] * 180.0 / M_PI);
    ImGui::SetNextItemWidth(112);
    const std::string label = model->DofName(d);
    const float lo = static_cast<float>(jaw ? model->DofMin(d) * 180 / M_PI : model->DofMin(d));
    const float hi = static_cast<float>(jaw ? model->DofMax(d) * 180 / M_PI : model->DofMax(d));
    if (ImGui::SliderFloat(label.c_str(), &value, lo, hi, jaw ? "%.1f deg" : "%.2f")) {
      dofs[d] = jaw ? value * M_PI / 180.0 : value;
      session.SetPose(dofs);
    }
    if (ImGui::IsItemHovered()) f.hovered_dof = d;
    if (ImGui::IsItemClicked(ImGuiMouseButton_Right) && !jaw) f.selected_muscle = d;
  }
  ImGui::EndChild();
  if (ImGui::CollapsingHeader("Muscle editor")) DrawEditor(studio);

  studio.viewport_hooks.overlay = [&studio](OverlayRenderer& overlay) { DrawMuscleOverlay(studio, overlay); };
  studio.viewport_hooks.hovered = [&studio](const std::optional<PickHit>& hit) {
    // Hovering the surface highlights the muscle that moves this vertex most.
    FaceStepState& s = studio.face_step;
    s.surface_hovered_dof = -1;
    const face::FaceModel* m = studio.session.face().model.get();
    if (!hit || !m) return;
    const auto dofs = m->DofsAffectingVertex(hit->vertex);
    if (!dofs.empty()) s.surface_hovered_dof = dofs.front();
  };
  if (f.editing) studio.viewport_hooks.picked = [&studio](const PickHit& hit) { MoveSelectedPoint(studio, hit); };
}

}  // namespace facecap::app
