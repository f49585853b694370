#include "app/studio/face_display.h"

namespace facecap::app {

bool UpdateFaceDisplay(FaceDisplay& d, const session::Session& session) {
  const session::FacePart& face = session.face();
  const session::PosePart& pose = session.pose();
  const bool physical = session.ik().mode == perform::DeformMode::kPhysical && face.model;
  const bool new_mesh = d.mesh_revision != face.mesh_revision;
  if (new_mesh) {
    d.mesh_revision = face.mesh_revision;
    d.positions_mm = face.rest.positions_mm;
    d.normals = ComputeVertexNormals(face.rest);
    d.mesh_dirty = true;
  }
  if (d.face_revision != face.revision) {  // another mesh or rig: the tissue is built anew
    d.face_revision = face.revision;
    d.tissue.reset();
    d.pose_revision = -1;
  }
  if (physical && !d.tissue) {
    d.tissue = std::make_unique<face::TissueModel>(*face.model);
    d.pose_revision = -1;
  }
  if (d.reset_revision != pose.reset_revision) {  // the pose was reset: the skin snaps to rest, no dynamics
    d.reset_revision = pose.reset_revision;
    if (d.tissue) d.tissue->Reset();
  }
  if (d.pose_revision != pose.revision) {
    d.pose_revision = pose.revision;
    if (physical) {
      d.tissue->SetDofs(pose.dofs);
    } else {
      if (!pose.positions_mm.empty())
        d.positions_mm = pose.positions_mm;
      else if (face.model && !pose.dofs.empty())
        face.model->DeformGeometric(pose.dofs, &d.positions_mm);
      else
        d.positions_mm = face.rest.positions_mm;
      ComputeVertexNormals(d.positions_mm, face.rest.triangles, &d.normals);
      d.geometry_dirty = true;
    }
  }
  if (physical) {
    d.tissue->StepFrame();  // one 60 Hz frame per UI frame (about 2 ms on the default face)
    d.positions_mm = d.tissue->positions_mm();
    ComputeVertexNormals(d.positions_mm, face.rest.triangles, &d.normals);
    d.geometry_dirty = true;
  }
  return new_mesh;
}

}  // namespace facecap::app
