#include "facecap/perform/ik_model.h"

#include <algorithm>

namespace facecap::perform {

Eigen::VectorXd IkModel::RestDofs() const {
  Eigen::VectorXd x(DofCount());
  for (int d = 0; d < DofCount(); ++d) {
    const DofInfo info = Dof(d);
    x(d) = std::clamp(0.0, info.lower, info.upper);
  }
  return x;
}

Eigen::VectorXd IkModel::LowerBounds() const {
  Eigen::VectorXd x(DofCount());
  for (int d = 0; d < DofCount(); ++d) x(d) = Dof(d).lower;
  return x;
}

Eigen::VectorXd IkModel::UpperBounds() const {
  Eigen::VectorXd x(DofCount());
  for (int d = 0; d < DofCount(); ++d) x(d) = Dof(d).upper;
  return x;
}

std::vector<std::string> IkModel::DofNames() const {
  std::vector<std::string> names;
  for (int d = 0; d < DofCount(); ++d) names.push_back(Dof(d).name);
  return names;
}

}  // namespace facecap::perform
