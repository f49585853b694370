// Marker -> mesh vertex correspondences (paper sec. 6.1): which vertex of the face mesh each
// marker belongs to. Entered by clicking in the Map step (Set / Clear), or proposed by
// SuggestCorrespondences and then accepted or fixed by the user. Archived in the setup file.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

namespace facecap::perform {

// One vertex per marker (-1 = not yet assigned), in layout order.
class Correspondences {
 public:
  Correspondences() = default;
  explicit Correspondences(std::vector<std::string> marker_names);

  int marker_count() const { return static_cast<int>(names_.size()); }
  const std::vector<std::string>& marker_names() const { return names_; }
  // The vertex of marker i, nullopt when unassigned. Throws facecap::Error for i out of range.
  std::optional<int> VertexOf(int marker) const;
  // Assigns (or re-assigns) a vertex to a marker. Throws facecap::Error for a marker out of range
  // or a negative vertex. Two markers may not share a vertex: the earlier one is cleared and its
  // index returned, so the UI can say so.
  std::optional<int> Set(int marker, int vertex);
  void Clear(int marker);  // throws for a marker out of range
  void ClearAll();
  int AssignedCount() const;
  bool IsComplete() const { return AssignedCount() == marker_count(); }
  // (marker, vertex) pairs for the assigned markers, in marker order.
  std::vector<std::pair<int, int>> Pairs() const;
  // Throws facecap::Error naming `where` and the marker whose vertex is not below vertex_count.
  void CheckAgainstMesh(int vertex_count, const std::string& where) const;

  // {"markers":[{"name":"brow_l","vertex":123}, {"name":"chin","vertex":null}, ...]}
  nlohmann::json ToJson() const;
  // Throws facecap::Error naming `where`, the entry and the field that is wrong.
  static Correspondences FromJson(const nlohmann::json& j, const std::string& where);

 private:
  std::vector<std::string> names_;
  std::vector<int> vertex_;
};

// Options for SuggestCorrespondences.
struct SuggestOptions {
  bool fit_all_markers = true;  // after the anchor fit, refit the similarity on every marker's
                                // canonical position (false = anchors only)
  bool IsValid(std::string* error) const;
};

// A proposal for each marker and how it was found.
struct CorrespondenceSuggestion {
  Correspondences correspondences;
  // mesh_from_head as a similarity: x_mesh = scale * R * x_head + t.
  double scale = 1.0;
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d t_mm = Eigen::Vector3d::Zero();
  std::vector<double> distance_mm;  // per marker, from its aligned position to its vertex (NaN if none)
  double anchor_rms_mm = 0.0;       // residual of the anchor similarity fit, mesh mm
  double rms_distance_mm = 0.0;     // RMS of distance_mm over the assigned markers
};

// Aligns the neutral markers (head frame) to the mesh by a similarity (Umeyama 1991) from the
// anchors' neutral positions to their canonical layout positions (mesh frame), then proposes the
// nearest vertex among `candidate_vertices` (all vertices when empty) for each marker, optionally
// refining the similarity on all markers' canonical positions. Two markers never share a
// vertex: the marker nearest its vertex keeps it, the other takes its next nearest. Markers whose neutral
// position is NaN (never seen) stay unassigned. Throws facecap::Error for mismatched sizes, fewer
// than 3 usable anchors, collinear anchors, an empty mesh or a candidate vertex out of range.
CorrespondenceSuggestion SuggestCorrespondences(const std::vector<std::string>& marker_names,
                                                const std::vector<Eigen::Vector3d>& neutral_in_head_mm,
                                                const std::vector<Eigen::Vector3d>& canonical_in_mesh_mm,
                                                const std::vector<int>& anchor_indices,
                                                const std::vector<Eigen::Vector3f>& mesh_positions_mm,
                                                const std::vector<int>& candidate_vertices = {},
                                                const SuggestOptions& options = {});

}  // namespace facecap::perform
