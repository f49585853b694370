// The Session's actor calibration (issue 12): the loaded marker take as a range-of-motion take,
// fitted into the face's rig (perform/rom_take.h, perform/actor_rig_fit.h).
#include <algorithm>
#include <cstdio>

#include "facecap/core/assets.h"
#include "facecap/core/error.h"
#include "facecap/session/session.h"

namespace facecap::session {

Status Session::UseNeutralFrames(const perform::FrameRange& range) {
  const auto refuse = [this](const std::string& why) {
    log_.Error("neutral frames: " + why);
    return Status{false, why};
  };
  if (!mapping_.take || mapping_.source != MarkerSource::kTake) return refuse("no marker take is loaded");
  const MarkerTake& take = *mapping_.take;
  if (mapping_.names != take.names) return refuse("the markers being mapped are not the take's");
  std::vector<Eigen::Vector3d> neutral;
  try {
    neutral = perform::MeanPose(take.in_head_mm, take.frame_numbers, range);
  } catch (const std::exception& e) {
    return refuse(e.what());
  }
  mapping_.neutral_in_head_mm = std::move(neutral);
  perform::FrameRange unnamed = range;  // "30-45": a parser's "hold_1" is no name for a neutral
  unnamed.name.clear();
  mapping_.neutral_frames = unnamed.ToString();
  mapping_.rbf.reset();  // fitted on the old neutral
  mapping_.rbf_summary = {};
  ++mapping_.revision;
  UpdateAlignment();
  const std::string line = "neutral: the mean of frames " + mapping_.neutral_frames + " of the take";
  log_.Info(line);
  return {true, line};
}

JobHandle Session::FitActorRig(const perform::RomDescription& rom, const perform::ActorFitOptions& options) {
  face_.actor_fit_job = StartActorFit(rom, options);
  return face_.actor_fit_job;
}

JobHandle Session::StartActorFit(const perform::RomDescription& rom, const perform::ActorFitOptions& options) {
  const std::string name = "Fit the rig to the actor";
  if (!face_.model) return jobs_.Finished(name, "no face model: load a mesh with a rig (Face step)");
  if (!mapping_.take) return jobs_.Finished(name, "no marker take: load the range-of-motion take (Map step)");
  if (!mapping_.Ready())
    return jobs_.Finished(name, "the mapping is not ready: pair at least 4 markers and fit the RBF");
  std::string why;
  if (!options.IsValid(&why) || !rom.detection.IsValid(&why)) return jobs_.Finished(name, why);
  auto take = mapping_.take;
  auto model = face_.model;
  const perform::Correspondences corr = mapping_.correspondences;
  const perform::Rbf3d rbf = *mapping_.rbf;
  // The mapping's neutral (its marker order) in the take's order, by name; else the take's own.
  std::vector<Eigen::Vector3d> neutral = take->neutral_in_head_mm;
  for (size_t i = 0; i < take->names.size(); ++i) {
    const auto it = std::find(mapping_.names.begin(), mapping_.names.end(), take->names[i]);
    const size_t k = it - mapping_.names.begin();
    if (it != mapping_.names.end() && k < mapping_.neutral_in_head_mm.size() &&
        mapping_.neutral_in_head_mm[k].allFinite())
      neutral[i] = mapping_.neutral_in_head_mm[k];
  }
  struct Result {
    perform::RomFit fit;
    std::shared_ptr<const face::FaceModel> model;
  };
  auto result = std::make_shared<Result>();
  const int face_revision = face_.revision, mapping_revision = mapping_.revision;
  const std::string neutral_frames = mapping_.neutral_frames;
  return jobs_.Submit(
      name,
      [=](JobContext& context) {
        context.SetStage("fitting " + std::to_string(model->DofCount() - 1) + " muscles");
        result->fit = perform::FitRigToRomTake(*model, corr, rbf, take->names, take->in_head_mm, take->frame_numbers,
                                               neutral, rom, options);
        result->model = std::make_shared<face::FaceModel>(model->rest(), result->fit.rig);
      },
      [this, result, take, face_revision, mapping_revision, neutral_frames] {
        if (face_.revision != face_revision || mapping_.revision != mapping_revision)
          throw Error("the face or the mapping changed meanwhile; the fit was dropped");
        const bool same_dofs = face_.model->DofCount() == result->model->DofCount();
        face_.model = result->model;
        face_.rig_edited = true;
        face_.actor_fit_model = result->model;
        face_.actor_fit = result->fit.ToJson(take->source);
        // The neutral came from the mapping: from a range of the take when UseNeutralFrames chose one.
        if (result->fit.neutral.first < 0 && !neutral_frames.empty()) face_.actor_fit["neutral"] = neutral_frames;
        face_.actor_fit_result = std::make_shared<const perform::RomFit>(result->fit);
        ++face_.revision;
        if (same_dofs)
          SetPose(pose_.dofs);
        else
          ResetPose();
        char line[256];
        std::snprintf(line, sizeof line,
                      "actor fit: %d muscles fitted to %zu holds, IK residual %.2f -> %.2f mm RMS (%s)",
                      result->fit.summary.muscles_fitted, result->fit.holds.size(), result->fit.summary.initial_rms_mm,
                      result->fit.summary.final_rms_mm, result->fit.summary.message.c_str());
        log_.Info(line);
      });
}

}  // namespace facecap::session
