// Gated one-to-one assignment (the Hungarian method, Kuhn 1955 / Munkres 1957, in the
// shortest-augmenting-path form with potentials): each row takes at most one column and each
// column at most one row, minimising the summed cost; pairs costlier than their row's gate are
// never made and such rows stay unassigned (leaving a row unassigned costs its gate).
#pragma once

#include <Eigen/Core>
#include <vector>

namespace facecap {

// cost: rows x cols, finite entries (use +inf for forbidden pairs); gate_per_row: size rows, > 0.
// Returns for each row the column it takes, or -1. Throws facecap::Error on a size mismatch,
// a NaN cost or a non-positive gate.
std::vector<int> SolveGatedAssignment(const Eigen::MatrixXd& cost, const std::vector<double>& gate_per_row);

}  // namespace facecap
