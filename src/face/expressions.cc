#include "facecap/face/expressions.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>

#include "facecap/core/error.h"
#include "facecap/core/json_file.h"

namespace facecap::face {
namespace {

double DofRange(const MuscleRig& rig, int k) {
  if (k == rig.DofCount() - 1) return std::max(1e-9, rig.jaw.max_angle_rad - rig.jaw.min_angle_rad);
  return std::max(1e-9, rig.muscles[k].max_contraction - rig.muscles[k].min_contraction);
}
std::pair<double, double> DofLimits(const MuscleRig& rig, int k) {
  if (k == rig.DofCount() - 1) return {rig.jaw.min_angle_rad, rig.jaw.max_angle_rad};
  return {rig.muscles[k].min_contraction, rig.muscles[k].max_contraction};
}

// Unclamped, range-normalised direction of an expression.
std::vector<double> Direction(const MuscleRig& rig, const Expression& e) {
  std::vector<double> d(rig.DofCount(), 0.0);
  for (const auto& [name, value] : e.dofs) {
    const int k = rig.FindMuscle(name);
    if (k < 0) throw Error("expression '" + e.name + "': the rig has no DOF named '" + name + "'");
    d[k] = value / DofRange(rig, k);
  }
  return d;
}

}  // namespace

std::vector<Expression> LoadExpressions(const std::string& path) {
  const nlohmann::json j = ReadJsonFile(path, "expression file");
  if (!j.contains("expressions") || !j["expressions"].is_array()) throw Error(path + ": missing array 'expressions'");
  std::vector<Expression> out;
  for (const auto& ej : j["expressions"]) {
    if (!ej.contains("name") || !ej["name"].is_string()) throw Error(path + ": an expression has no 'name'");
    Expression e;
    e.name = ej["name"];
    const std::string where = path + ": expression '" + e.name + "'";
    if (!ej.contains("dofs") || !ej["dofs"].is_object()) throw Error(where + ": missing object 'dofs'");
    for (const auto& [name, v] : ej["dofs"].items()) {
      if (!v.is_number() || !std::isfinite(v.get<double>()))
        throw Error(where + ": field 'dofs." + name + "' must be a finite number");
      e.dofs[name] = v.get<double>();
    }
    for (const Expression& other : out)
      if (other.name == e.name) throw Error(where + ": duplicate expression name");
    out.push_back(e);
  }
  return out;
}

const Expression& FindExpression(const std::vector<Expression>& expressions, const std::string& name) {
  for (const Expression& e : expressions)
    if (e.name == name) return e;
  std::string known;
  for (const Expression& e : expressions) known += (known.empty() ? "" : ", ") + e.name;
  throw Error("no expression named '" + name + "' (known: " + known + ")");
}

std::vector<double> BlendExpressions(const MuscleRig& rig,
                                     const std::vector<std::pair<const Expression*, double>>& weighted) {
  std::vector<double> out(rig.DofCount(), 0.0);
  for (const auto& [e, w] : weighted) {
    if (!std::isfinite(w) || w < 0) throw Error("expression '" + e->name + "': intensity must be a finite number >= 0");
    for (const auto& [name, value] : e->dofs) {
      const int k = rig.FindMuscle(name);
      if (k < 0) throw Error("expression '" + e->name + "': the rig has no DOF named '" + name + "'");
      out[k] += w * value;
    }
  }
  for (int k = 0; k < rig.DofCount(); ++k) {
    const auto [lo, hi] = DofLimits(rig, k);
    out[k] = std::clamp(out[k], lo, hi);
  }
  return out;
}

std::vector<double> ExpressionDofs(const MuscleRig& rig, const Expression& e, double intensity) {
  return BlendExpressions(rig, {{&e, intensity}});
}

ExpressionEstimate EstimateExpression(const MuscleRig& rig, const std::vector<Expression>& expressions,
                                      const std::vector<double>& dofs) {
  if (static_cast<int>(dofs.size()) != rig.DofCount())
    throw Error("expression estimate: got " + std::to_string(dofs.size()) + " DOFs, the rig has " +
                std::to_string(rig.DofCount()));
  std::vector<double> x(dofs.size());
  double xx = 0;
  for (size_t k = 0; k < dofs.size(); ++k) {
    x[k] = (std::isfinite(dofs[k]) ? dofs[k] : 0.0) / DofRange(rig, static_cast<int>(k));
    xx += x[k] * x[k];
  }
  ExpressionEstimate est;
  if (std::sqrt(xx) < 0.05) {  // within 5% of the ranges of rest
    est.confidence = 1.0 - std::sqrt(xx) / 0.05;
    return est;
  }
  double best = -2, second = -2;
  for (const Expression& e : expressions) {
    const std::vector<double> d = Direction(rig, e);
    double xd = 0, dd = 0;
    for (size_t k = 0; k < d.size(); ++k) xd += x[k] * d[k], dd += d[k] * d[k];
    if (dd <= 0) continue;
    const double cosine = xd / std::sqrt(xx * dd);
    if (cosine > best) {
      second = best;
      est.runner_up = est.name;
      best = cosine;
      est.name = e.name;
      est.intensity = std::max(0.0, xd / dd);
    } else if (cosine > second) {
      second = cosine;
      est.runner_up = e.name;
    }
  }
  if (best <= 0) {
    est = ExpressionEstimate{};
    return est;
  }
  // Lowered when the runner-up is nearly as close (an ambiguous blend).
  const double margin = second > 0 ? std::min(1.0, (best - second) / 0.2) : 1.0;
  est.confidence = std::clamp(best * (0.5 + 0.5 * margin), 0.0, 1.0);
  return est;
}

}  // namespace facecap::face
