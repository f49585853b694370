// The physical mode's skin does not fold as the jaw opens: after the static settle, the jaw from
// -2 to 20 deg leaves no epidermis triangle turned over (docs/face.md, "Physical mode").
#include <algorithm>
#include <cmath>

#include <gtest/gtest.h>

#include "tissue_fold_count.h"

namespace facecap::face {
namespace {

using fold_test::Model;
using fold_test::SettledFolds;

TEST(TissueFolds, JawAcrossItsRange) {
  TissueModel tissue(Model());
  for (const double deg : {-2.0, 5.0, 10.0, 15.0, 20.0}) {
    std::vector<double> dofs = Model().RestDofs();
    dofs[Model().JawDof()] =
        std::clamp(deg * M_PI / 180.0, Model().DofMin(Model().JawDof()), Model().DofMax(Model().JawDof()));
    EXPECT_EQ(SettledFolds(&tissue, dofs, "jaw_" + std::to_string(static_cast<int>(deg))), 0) << deg << " deg";
  }
}

}  // namespace
}  // namespace facecap::face
