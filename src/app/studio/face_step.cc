#include "app/studio/face_step.h"
#include "facecap/core/assets.h"

#include <imgui.h>

#include <cmath>
#include <filesystem>

#include "app/studio/studio_state.h"
#include "facecap/core/error.h"
#include "facecap/face/muscle_rig.h"

namespace facecap::app {
namespace {

namespace fs = std::filesystem;
const Eigen::Vector4f kLinearColour(0.95f, 0.35f, 0.30f, 1.f);
const Eigen::Vector4f kSphincterColour(0.35f, 0.75f, 1.f, 1.f);
const Eigen::Vector4f kHighlight(1.f, 0.9f, 0.2f, 1.f);

std::string ExpressionsPath() { return AssetPath("expressions/universal.json"); }

// Builds the face model for the current mesh from `rig` (or from the rig file) on a worker.
void SubmitBuildModel(Studio& studio, std::shared_ptr<face::MuscleRig> rig) {
  FaceStepState& f = studio.face_step;
  f.building = true;
  f.model_mesh_path = studio.face.path;
  const std::string rig_path = RigPathForMesh(studio.face.path);
  auto mesh = std::make_shared<Mesh>(studio.face.rest);
  auto built = std::make_shared<std::shared_ptr<face::FaceModel>>();
  auto tissue = std::make_shared<std::unique_ptr<face::TissueModel>>();
  auto expressions = std::make_shared<std::vector<face::Expression>>();
  const bool physical = f.physical;
  studio.jobs.Submit(
      "Build muscle rig",
      [=](JobContext& context) {
        const face::MuscleRig r = rig ? *rig : face::LoadMuscleRig(rig_path);
        *built = std::make_shared<face::FaceModel>(*mesh, r);
        context.progress = 0.5f;
        if (physical) *tissue = std::make_unique<face::TissueModel>(**built);
        *expressions = face::LoadExpressions(ExpressionsPath());
      },
      [&studio, built, tissue, expressions, rig_path] {
        FaceStepState& s = studio.face_step;
        s.building = false;
        if (s.model_mesh_path != studio.face.path) return;  // the mesh changed meanwhile
        const bool same_dofs = s.model && s.model->DofCount() == (*built)->DofCount();
        s.model = *built;
        s.tissue = std::move(*tissue);
        s.expressions = *expressions;
        s.rig_path = rig_path;
        if (!same_dofs) s.dofs = s.model->RestDofs();
        if (!s.start_expression.empty()) {
          for (size_t e = 0; e < s.expressions.size(); ++e)
            if (s.expressions[e].name == s.start_expression) {
              s.expression = static_cast<int>(e);
              s.dofs = face::ExpressionDofs(s.model->rig(), s.expressions[e], s.intensity);
            }
          s.start_expression.clear();
        }
        s.dofs_dirty = true;
        studio.log.Info("muscle rig: " + std::to_string(s.model->DofCount() - 1) + " muscles and a jaw on " +
                        fs::path(studio.face.path).filename().string());
      });
  // A failed build leaves `building` set; clear it when no job is running any more.
}

void ApplyDofs(Studio& studio) {
  FaceStepState& f = studio.face_step;
  if (!f.model) return;
  f.dofs = f.model->ClampDofs(f.dofs);
  if (f.physical && f.tissue) {
    f.tissue->SetDofs(f.dofs);
  } else {
    f.model->DeformGeometric(f.dofs, &studio.face.positions_mm);
    ComputeVertexNormals(studio.face.positions_mm, studio.face.rest.triangles, &studio.face.normals);
    studio.face.geometry_dirty = true;
  }
}

void DrawMuscleOverlay(Studio& studio, OverlayRenderer& overlay) {
  const FaceStepState& f = studio.face_step;
  if (!f.model || !f.show_muscles) return;
  const face::MuscleRig& rig = f.model->rig();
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
              Eigen::AngleAxisf(sign * static_cast<float>(muscle.zone_half_angle_rad), dir.cross(side).normalized()) * dir;
          overlay.Line(muscle.bone_mm, muscle.bone_mm + reach * edge, Eigen::Vector4f(c[0], c[1], c[2], 0.5f));
        }
      }
    } else {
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
  const bool jaw_hot = hovered == f.model->JawDof();
  overlay.Line(jaw.hinge_mm - 60.f * jaw.axis, jaw.hinge_mm + 60.f * jaw.axis,
               jaw_hot ? kHighlight : Eigen::Vector4f(0.6f, 0.9f, 0.5f, 0.9f));
  // Vertices the hovered DOF moves.
  if (hovered >= 0 && hovered < f.model->JawDof()) {
    for (int v : f.model->AffectedVertices(hovered))
      overlay.Point(studio.face.positions_mm[v], Eigen::Vector4f(1.f, 0.85f, 0.2f, 0.55f), 3.f);
  } else if (jaw_hot) {
    const auto& w = f.model->JawWeights();
    for (size_t v = 0; v < w.size(); v += 3)
      if (w[v] > 0.05f) overlay.Point(studio.face.positions_mm[v], Eigen::Vector4f(0.6f, 0.9f, 0.5f, 0.6f * w[v]), 3.f);
  }
}

// Moves the selected muscle's point to a clicked surface point (bones sit 8 mm under the skin).
void MoveSelectedPoint(Studio& studio, const PickHit& hit) {
  FaceStepState& f = studio.face_step;
  if (!f.model || f.selected_muscle < 0) return;
  auto rig = std::make_shared<face::MuscleRig>(f.model->rig());
  face::Muscle& m = rig->muscles[f.selected_muscle];
  const Eigen::Vector3f normal = studio.face.normals[hit.vertex];
  switch (f.edit_point) {
    case MusclePoint::kBone: m.bone_mm = hit.point_mm - 8.f * normal; break;
    case MusclePoint::kInsertion: m.insertion_mm = hit.point_mm; break;
    case MusclePoint::kCentre: m.centre_mm = hit.point_mm - 2.f * normal; break;
  }
  try {
    rig->Validate("edited rig");
  } catch (const Error& e) {
    studio.log.Warning(std::string("that point is not accepted: ") + e.what());
    return;
  }
  f.rig_edited = true;
  SubmitBuildModel(studio, rig);
}

void DrawEditor(Studio& studio) {
  FaceStepState& f = studio.face_step;
  const face::MuscleRig& rig = f.model->rig();
  std::vector<const char*> names;
  for (const auto& m : rig.muscles) names.push_back(m.name.c_str());
  ImGui::SetNextItemWidth(-1);
  ImGui::Combo("##muscle", &f.selected_muscle, names.data(), static_cast<int>(names.size()));
  if (f.selected_muscle < 0 || f.selected_muscle >= static_cast<int>(rig.muscles.size())) return;
  const face::Muscle& m = rig.muscles[f.selected_muscle];
  ImGui::Checkbox("Click the surface to move", &f.editing);
  if (ImGui::IsItemHovered()) ImGui::SetTooltip("While on, a click on the face moves the chosen point of this muscle");
  if (m.type == face::MuscleType::kLinear) {
    ImGui::RadioButton("Bone", reinterpret_cast<int*>(&f.edit_point), static_cast<int>(MusclePoint::kBone));
    ImGui::SameLine();
    ImGui::RadioButton("Insertion", reinterpret_cast<int*>(&f.edit_point), static_cast<int>(MusclePoint::kInsertion));
    ImGui::TextDisabled("bone (%.0f, %.0f, %.0f)  insertion (%.0f, %.0f, %.0f) mm", m.bone_mm.x(), m.bone_mm.y(),
                        m.bone_mm.z(), m.insertion_mm.x(), m.insertion_mm.y(), m.insertion_mm.z());
  } else {
    f.edit_point = MusclePoint::kCentre;
    ImGui::TextDisabled("centre (%.0f, %.0f, %.0f) mm, semi-axes %.0f x %.0f x %.0f mm", m.centre_mm.x(), m.centre_mm.y(),
                        m.centre_mm.z(), m.semi_axes_mm.x(), m.semi_axes_mm.y(), m.semi_axes_mm.z());
  }
  if (ImGui::Button("Duplicate")) {
    auto edited = std::make_shared<face::MuscleRig>(rig);
    face::Muscle copy = m;
    copy.name = m.name + "_copy";
    edited->muscles.push_back(copy);
    f.rig_edited = true;
    SubmitBuildModel(studio, edited);
  }
  ImGui::SameLine();
  if (ImGui::Button("Remove") && rig.muscles.size() > 1) {
    auto edited = std::make_shared<face::MuscleRig>(rig);
    edited->muscles.erase(edited->muscles.begin() + f.selected_muscle);
    f.selected_muscle = -1;
    f.rig_edited = true;
    SubmitBuildModel(studio, edited);
  }
  ImGui::SameLine();
  if (ImGui::Button("Save rig")) {
    try {
      face::SaveMuscleRig(rig, f.rig_path);
      f.rig_edited = false;
      studio.log.Info("saved the muscle rig to " + f.rig_path);
    } catch (const std::exception& e) {
      studio.log.Error(e.what());
    }
  }
  if (f.rig_edited) ImGui::TextColored(ImVec4(1, 0.8f, 0.3f, 1), "unsaved changes: %s", f.rig_path.c_str());
}

}  // namespace

std::string RigPathForMesh(const std::string& mesh_path) {
  if (fs::path(mesh_path).filename() == "default_face.obj")
    return AssetPath("rigs/default_rig.json");
  fs::path p(mesh_path);
  return (p.parent_path() / (p.stem().string() + "_rig.json")).string();
}

void TickFaceStep(Studio& studio) {
  FaceStepState& f = studio.face_step;
  if (!studio.face.path.empty() && f.model_mesh_path != studio.face.path && !f.building) {
    f.model.reset();
    f.tissue.reset();
    if (fs::exists(RigPathForMesh(studio.face.path))) {
      SubmitBuildModel(studio, nullptr);
    } else {
      f.model_mesh_path = studio.face.path;  // no rig: the panel offers to carry the default one
    }
  }
  if (f.building && !studio.jobs.Busy()) f.building = false;  // the build failed (logged)
  if (!f.model) return;
  if (f.dofs_dirty) {
    ApplyDofs(studio);
    f.dofs_dirty = false;
  }
  if (f.physical && f.tissue) {
    f.tissue->StepFrame();  // one 60 Hz frame per UI frame (about 2 ms on the default face)
    studio.face.positions_mm = f.tissue->positions_mm();
    ComputeVertexNormals(studio.face.positions_mm, studio.face.rest.triangles, &studio.face.normals);
    studio.face.geometry_dirty = true;
  }
}

void DrawFaceStep(Studio& studio) {
  DrawMeshSection(studio);
  FaceStepState& f = studio.face_step;
  ImGui::Separator();
  if (!f.model) {
    if (f.building) {
      ImGui::TextDisabled("Building the muscle rig...");
    } else if (!studio.face.path.empty()) {
      ImGui::TextWrapped("No muscle rig for this mesh (%s). The Map step carries the default rig onto it.",
                         RigPathForMesh(studio.face.path).c_str());
    }
    return;
  }
  f.hovered_dof = -1;
  ImGui::TextColored(ImVec4(0.6f, 0.8f, 1.f, 1.f), "Muscles");
  bool mode_changed = ImGui::RadioButton("Geometric", !f.physical) && f.physical;
  if (mode_changed) f.physical = false;
  ImGui::SameLine();
  if (ImGui::RadioButton("Physical (layered skin)", f.physical) && !f.physical) {
    f.physical = true;
    mode_changed = true;
    if (!f.tissue) SubmitBuildModel(studio, std::make_shared<face::MuscleRig>(f.model->rig()));
  }
  if (mode_changed) f.dofs_dirty = true;
  ImGui::Checkbox("Show muscles", &f.show_muscles);
  if (ImGui::IsItemHovered())
    ImGui::SetTooltip("Linear muscles as red arrows (bone to insertion), sphincters as blue ellipses,\n"
                      "the jaw axis in green. Hover a slider or the face to see what a muscle moves;\n"
                      "right-click a slider to select the muscle for the editor.");

  if (!f.expressions.empty()) {
    for (int e = 0; e < static_cast<int>(f.expressions.size()); ++e) {
      if (e % 3 != 0) ImGui::SameLine();
      if (ImGui::Button(f.expressions[e].name.c_str(), ImVec2(100, 0))) {
        f.expression = e;
        f.dofs = face::ExpressionDofs(f.model->rig(), f.expressions[e], f.intensity);
        f.dofs_dirty = true;
      }
    }
    ImGui::SetNextItemWidth(160);
    if (ImGui::SliderFloat("Intensity", &f.intensity, 0.f, 1.f, "%.2f")) {
      f.dofs = face::ExpressionDofs(f.model->rig(), f.expressions[f.expression], f.intensity);
      f.dofs_dirty = true;
    }
    ImGui::SameLine();
    if (ImGui::Button("Reset")) {
      f.dofs = f.model->RestDofs();
      f.dofs_dirty = true;
      if (f.tissue) f.tissue->Reset();
    }
    const auto estimate = face::EstimateExpression(f.model->rig(), f.expressions, f.dofs);
    ImGui::TextDisabled("Reads as %s (intensity %.2f, confidence %.0f%%)", estimate.name.c_str(), estimate.intensity,
                        100.0 * estimate.confidence);
  }

  ImGui::BeginChild("dofs", ImVec2(0, ImGui::GetContentRegionAvail().y * 0.62f), true);
  for (int d = 0; d < f.model->DofCount(); ++d) {
    float value = static_cast<float>(f.dofs[d]);
    const bool jaw = d == f.model->JawDof();
    if (jaw) value = static_cast<float>(f.dofs[d] * 180.0 / M_PI);
    ImGui::SetNextItemWidth(112);
    const std::string label = f.model->DofName(d);
    const float lo = static_cast<float>(jaw ? f.model->DofMin(d) * 180 / M_PI : f.model->DofMin(d));
    const float hi = static_cast<float>(jaw ? f.model->DofMax(d) * 180 / M_PI : f.model->DofMax(d));
    if (ImGui::SliderFloat(label.c_str(), &value, lo, hi, jaw ? "%.1f deg" : "%.2f")) {
      f.dofs[d] = jaw ? value * M_PI / 180.0 : value;
      f.dofs_dirty = true;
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
    if (!hit || !s.model) return;
    const auto dofs = s.model->DofsAffectingVertex(hit->vertex);
    if (!dofs.empty()) s.surface_hovered_dof = dofs.front();
  };
  if (f.editing) studio.viewport_hooks.picked = [&studio](const PickHit& hit) { MoveSelectedPoint(studio, hit); };
}

}  // namespace facecap::app
