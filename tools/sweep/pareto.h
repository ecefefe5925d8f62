// The Pareto front of a sweep's points (docs/design-space.md, "Pareto"): the points no other
// point beats on every objective, all minimised. Points with the same objectives are one
// design: the lowest index stands for them on the front, the others are listed as its equals.
#pragma once

#include <cstdint>
#include <vector>

namespace sweep {

struct Objectives {
  int64_t index = 0;
  std::vector<double> values;  // to minimise, the same count for every point
};

struct FrontPoint {
  int64_t index = 0;
  std::vector<int64_t> equals;  // points with the same objectives (higher indices)
};

// Whether `a` dominates `b`: no worse on every objective and better on one.
bool dominates(const Objectives& a, const Objectives& b);

// The front, ordered by the objectives lexicographically (the first objective ascending, ties
// by the next), then by index. Deterministic: the order of `points` does not matter.
std::vector<FrontPoint> pareto_front(std::vector<Objectives> points);

}  // namespace sweep
