// The face as the viewport draws it: the session's mesh in the session's pose, deformed
// geometrically (or taken from the performance worker), or by the layered tissue in physical
// mode, which is stepped once per UI frame. Derived each frame from the session's revisions.
#pragma once

#include <Eigen/Core>
#include <memory>
#include <vector>

#include "facecap/face/tissue_model.h"
#include "facecap/session/session.h"

namespace facecap::app {

struct FaceDisplay {
  std::vector<Eigen::Vector3f> positions_mm;  // drawn this frame
  std::vector<Eigen::Vector3f> normals;
  bool geometry_dirty = false;                // positions changed: re-upload
  bool mesh_dirty = false;                    // a new mesh: re-upload everything
  std::unique_ptr<face::TissueModel> tissue;  // physical mode only
  int face_revision = -1, mesh_revision = -1, pose_revision = -1, reset_revision = -1;
};

// Brings `display` up to the session's face and pose. Returns true when a new mesh arrived.
bool UpdateFaceDisplay(FaceDisplay& display, const session::Session& session);

}  // namespace facecap::app
