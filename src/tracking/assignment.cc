#include "facecap/tracking/assignment.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "facecap/core/error.h"

namespace facecap {
namespace {

// Row-major, so the inner loop below reads a row of costs contiguously (the same values as the
// column-major matrix it is filled like: only the memory order differs).
using RowMajorMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

// Min-cost perfect assignment on a square matrix a (n x n, 1-based inside), O(n^3).
std::vector<int> Hungarian(const RowMajorMatrix& a) {
  const int n = static_cast<int>(a.rows());
  const double inf = std::numeric_limits<double>::infinity();
  std::vector<double> u(n + 1, 0), v(n + 1, 0);
  std::vector<int> p(n + 1, 0), way(n + 1, 0);
  // Allocated once and reset for each row (the same values as fresh vectors).
  std::vector<double> minv(n + 1);
  std::vector<char> used(n + 1);
  for (int i = 1; i <= n; ++i) {
    p[0] = i;
    int j0 = 0;
    std::fill(minv.begin(), minv.end(), inf);
    std::fill(used.begin(), used.end(), false);
    do {
      used[j0] = true;
      const int i0 = p[j0];
      double delta = inf;
      int j1 = 0;
      for (int j = 1; j <= n; ++j) {
        if (used[j]) continue;
        const double cur = a(i0 - 1, j - 1) - u[i0] - v[j];
        if (cur < minv[j]) minv[j] = cur, way[j] = j0;
        if (minv[j] < delta) delta = minv[j], j1 = j;
      }
      for (int j = 0; j <= n; ++j) {
        if (used[j])
          u[p[j]] += delta, v[j] -= delta;
        else
          minv[j] -= delta;
      }
      j0 = j1;
    } while (p[j0] != 0);
    do {
      const int j1 = way[j0];
      p[j0] = p[j1];
      j0 = j1;
    } while (j0);
  }
  std::vector<int> row_to_col(n, -1);
  for (int j = 1; j <= n; ++j)
    if (p[j]) row_to_col[p[j] - 1] = j - 1;
  return row_to_col;
}

}  // namespace

std::vector<int> SolveGatedAssignment(const Eigen::MatrixXd& cost, const std::vector<double>& gate_per_row) {
  const int r = static_cast<int>(cost.rows()), c = static_cast<int>(cost.cols());
  if (static_cast<int>(gate_per_row.size()) != r)
    throw Error("assignment: " + std::to_string(gate_per_row.size()) + " gates for " + std::to_string(r) + " rows");
  for (double g : gate_per_row)
    if (!(g > 0) || !std::isfinite(g)) throw Error("assignment: gates must be positive and finite");
  if (cost.hasNaN()) throw Error("assignment: the cost matrix holds NaN");
  if (r == 0) return {};
  if (c == 0) return std::vector<int>(r, -1);
  // Square (r + c) problem: real block, a private "unassigned" column per row costing its gate,
  // a free dummy row per real column, and a free dummy-dummy block.
  double big = 1.0;
  for (double g : gate_per_row) big += g;
  big *= 4 * (r + c);
  const int n = r + c;
  RowMajorMatrix a = RowMajorMatrix::Constant(n, n, big);
  for (int i = 0; i < r; ++i) {
    for (int j = 0; j < c; ++j)
      if (cost(i, j) <= gate_per_row[i]) a(i, j) = cost(i, j);
    a(i, c + i) = gate_per_row[i];
  }
  for (int j = 0; j < c; ++j) a(r + j, j) = 0;
  a.block(r, c, c, r).setZero();
  const std::vector<int> full = Hungarian(a);
  std::vector<int> out(r, -1);
  for (int i = 0; i < r; ++i)
    if (full[i] < c && cost(i, full[i]) <= gate_per_row[i]) out[i] = full[i];
  return out;
}

}  // namespace facecap
