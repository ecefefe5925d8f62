#include "tools/sweep/pareto.h"

#include <algorithm>

namespace sweep {

bool dominates(const Objectives& a, const Objectives& b) {
  bool better = false;
  for (size_t k = 0; k < a.values.size(); ++k) {
    if (a.values[k] > b.values[k]) return false;
    better = better || a.values[k] < b.values[k];
  }
  return better;
}

std::vector<FrontPoint> pareto_front(std::vector<Objectives> points) {
  std::sort(points.begin(), points.end(), [](const Objectives& a, const Objectives& b) {
    if (a.values != b.values) return a.values < b.values;
    return a.index < b.index;
  });
  std::vector<FrontPoint> front;
  std::vector<const Objectives*> kept;
  for (const Objectives& p : points) {
    // Sorted: a point that dominates p, or equals it, comes before it.
    if (!kept.empty() && kept.back()->values == p.values) {
      front.back().equals.push_back(p.index);
      continue;
    }
    bool dominated = false;
    for (const Objectives* k : kept) dominated = dominated || dominates(*k, p);
    if (dominated) continue;
    kept.push_back(&p);
    front.push_back({p.index, {}});
  }
  return front;
}

}  // namespace sweep
