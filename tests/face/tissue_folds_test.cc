// The physical mode's skin does not fold: after the static settle, each expression at 1.0 leaves
// no epidermis triangle turned over (docs/face.md, "Physical mode").
#include <gtest/gtest.h>

#include "facecap/face/expressions.h"
#include "tissue_fold_count.h"

namespace facecap::face {
namespace {

using fold_test::InvertedTriangles;
using fold_test::kAssets;
using fold_test::Model;
using fold_test::SettledFolds;

TEST(TissueFolds, ExpressionsAtFullIntensity) {
  const std::vector<Expression> expressions = LoadExpressions(kAssets + "/expressions/universal.json");
  TissueModel tissue(Model());
  for (const Expression& e : expressions) {
    std::vector<Eigen::Vector3f> geometric;
    const std::vector<double> dofs = ExpressionDofs(Model().rig(), e, 1.0);
    Model().DeformGeometric(dofs, &geometric);
    ASSERT_EQ(InvertedTriangles(geometric), 0) << e.name;  // the geometric mode folds nothing
    EXPECT_EQ(SettledFolds(&tissue, dofs, e.name), 0) << e.name;
  }
}

}  // namespace
}  // namespace facecap::face
