#include "facecap/perform/layout_on_mesh.h"

#include <limits>

#include "facecap/core/error.h"
#include "facecap/perform/rbf.h"
#include "facecap/perform/rig_transfer.h"

namespace facecap::perform {

std::vector<Eigen::Vector3d> LayoutPositionsOnMesh(const MarkerLayout& layout, const Mesh& mesh,
                                                   const Mesh& layout_face, bool mesh_is_layout_face) {
  std::vector<Eigen::Vector3d> out;
  for (const auto& m : layout.markers) out.push_back(m.position_mm);
  if (mesh_is_layout_face) return out;
  const LandmarkPairs pairs = FindLandmarkPairs(layout_face, mesh);
  RbfOptions options;
  options.smoothing = 0.01;
  const Rbf3d warp = FitRbf(pairs.source_mm, pairs.target_mm, options);
  for (auto& p : out) p = warp.Map(p);
  return out;
}

CorrespondenceSuggestion SuggestFromLayout(const MarkerLayout& layout, const std::vector<std::string>& marker_names,
                                           const std::vector<Eigen::Vector3d>& neutral_in_head_mm, const Mesh& mesh,
                                           const Mesh& layout_face, bool mesh_is_layout_face) {
  const auto on_mesh = LayoutPositionsOnMesh(layout, mesh, layout_face, mesh_is_layout_face);
  std::vector<Eigen::Vector3d> canonical(marker_names.size(),
                                         Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN()));
  std::vector<int> anchors;
  for (size_t i = 0; i < marker_names.size(); ++i) {
    const auto k = layout.IndexOf(marker_names[i]);
    if (!k) continue;
    canonical[i] = on_mesh[*k];
    if (layout.markers[*k].anchor) anchors.push_back(static_cast<int>(i));
  }
  if (anchors.size() < 3)
    throw Error("auto-suggest: only " + std::to_string(anchors.size()) + " of layout '" + layout.name +
                "' anchors are among the markers; name the markers as the layout does");
  return SuggestCorrespondences(marker_names, neutral_in_head_mm, canonical, anchors, mesh.positions_mm);
}

}  // namespace facecap::perform
