#include "facecap/perform/actor_rig_fit.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "facecap/core/error.h"
#include "facecap/face/expressions.h"
#include "perform/default_face_fixture.h"

namespace facecap::perform {
namespace {

using testing::Face;

// An "actor" whose muscles sit a few mm off the default's: held expressions made by that rig at
// the marker vertices are the known truth the fit must move towards.
TEST(ActorRigFit, MovesTheRigTowardsTheActorsMarkers) {
  const auto& f = Face();
  const face::FaceModel& model = *f.model;
  const auto expressions =
      face::LoadExpressions(std::string(FACECAP_SOURCE_DIR) + "/assets/expressions/universal.json");
  for (unsigned seed : {3u, 8u}) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<float> u(-3.f, 3.f);
    face::MuscleRig actor = model.rig();
    for (auto& m : actor.muscles) {
      if (m.type != face::MuscleType::kLinear) continue;
      m.insertion_mm += Eigen::Vector3f(u(rng), u(rng), 0.5f * u(rng));
      m.bone_mm += Eigen::Vector3f(u(rng), u(rng), 0.5f * u(rng));
    }
    const face::FaceModel actor_model(model.rest(), actor);
    std::vector<std::vector<Eigen::Vector3d>> held;
    for (const auto& e : expressions) {
      std::vector<Eigen::Vector3f> p;
      actor_model.DeformVertices(face::ExpressionDofs(actor, e, 0.8), f.marker_vertices, &p);
      held.emplace_back();
      for (const auto& q : p) held.back().push_back(q.cast<double>());
    }
    ActorFitSummary s;
    const face::MuscleRig fitted = FitRigToActor(model, f.marker_vertices, held, {}, &s);
    std::printf("seed %u: IK residual %.3f -> %.3f mm, %d muscles fitted, %d iterations\n", seed, s.initial_rms_mm,
                s.final_rms_mm, s.muscles_fitted, s.iterations);
    EXPECT_LT(s.final_rms_mm, 0.8 * s.initial_rms_mm);
    EXPECT_GT(s.muscles_fitted, 3);
    ASSERT_EQ(fitted.muscles.size(), model.rig().muscles.size());
    for (size_t k = 0; k < fitted.muscles.size(); ++k) {
      EXPECT_EQ(fitted.muscles[k].name, model.rig().muscles[k].name);
      EXPECT_LE((fitted.muscles[k].bone_mm - model.rig().muscles[k].bone_mm).cwiseAbs().maxCoeff(), 6.0f + 1e-4f);
    }
  }
}

TEST(ActorRigFit, HeldNeutralLeavesTheRigAlone) {
  const auto& f = Face();
  std::vector<Eigen::Vector3d> neutral;
  for (int v : f.marker_vertices) neutral.push_back(f.model->rest().positions_mm[v].cast<double>());
  ActorFitSummary s;
  const face::MuscleRig fitted = FitRigToActor(*f.model, f.marker_vertices, {neutral, neutral}, {}, &s);
  EXPECT_NEAR(s.initial_rms_mm, 0.0, 1e-6);
  EXPECT_EQ(s.muscles_fitted, 0);
  for (size_t k = 0; k < fitted.muscles.size(); ++k)
    EXPECT_EQ(fitted.muscles[k].bone_mm, f.model->rig().muscles[k].bone_mm);
}

TEST(ActorRigFit, BadInputThrows) {
  const auto& f = Face();
  std::vector<Eigen::Vector3d> neutral;
  for (int v : f.marker_vertices) neutral.push_back(f.model->rest().positions_mm[v].cast<double>());
  EXPECT_THROW(FitRigToActor(*f.model, f.marker_vertices, {}), Error);
  EXPECT_THROW(FitRigToActor(*f.model, f.marker_vertices, {std::vector<Eigen::Vector3d>(3)}), Error);
  EXPECT_THROW(FitRigToActor(*f.model, {1, 2, 1 << 30}, {{neutral[0], neutral[1], neutral[2]}}), Error);
  ActorFitOptions bad;
  bad.min_scale = 1.5;
  EXPECT_THROW(FitRigToActor(*f.model, f.marker_vertices, {neutral}, bad), Error);
}

}  // namespace
}  // namespace facecap::perform
