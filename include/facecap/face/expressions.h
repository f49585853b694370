// The six universal expressions (Ekman) as contraction sets over a rig's DOFs, blending with an
// intensity, and estimating the nearest expression from a DOF vector (for the performance).
// assets/expressions/universal.json; format in docs/face.md.
#pragma once

#include <map>
#include <string>
#include <utility>
#include <vector>

#include "facecap/face/muscle_rig.h"

namespace facecap::face {

// One expression at full intensity: DOF name -> value (contraction; rad for the jaw).
struct Expression {
  std::string name;
  std::map<std::string, double> dofs;
};

// Loads expressions; errors name the file, the expression and the field.
std::vector<Expression> LoadExpressions(const std::string& path);
// Throws facecap::Error when `name` is not in the list.
const Expression& FindExpression(const std::vector<Expression>& expressions, const std::string& name);

// DOF vector (rig order, jaw last) for a weighted sum of expressions, each DOF clamped to its
// range. Throws facecap::Error for a DOF name the rig does not have, or a negative/non-finite weight.
std::vector<double> BlendExpressions(const MuscleRig& rig,
                                     const std::vector<std::pair<const Expression*, double>>& weighted);
std::vector<double> ExpressionDofs(const MuscleRig& rig, const Expression& e, double intensity);

// The nearest expression to a DOF vector: the direction of best cosine similarity in range-
// normalised DOF space, the intensity that best scales it onto the vector (least squares), and a
// confidence in [0, 1] (the cosine, lowered when the runner-up is nearly as close). A vector
// near rest gives "neutral".
struct ExpressionEstimate {
  std::string name = "neutral";
  double intensity = 0.0;
  double confidence = 0.0;
  std::string runner_up;
};
ExpressionEstimate EstimateExpression(const MuscleRig& rig, const std::vector<Expression>& expressions,
                                      const std::vector<double>& dofs);

}  // namespace facecap::face
