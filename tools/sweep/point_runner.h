// How a sweep's points are run: a function that computes one point's result line from its index
// (the sweep's shared work cached inside it), and a sink that records each line as it finishes.
// run_points runs them in this process, in the order given; tools/sweep/mpi_runner.h hands them
// out to the ranks of an MPI job instead. Either way `done` is called once per point, in the
// process that writes the results file.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace sweep {

// One point's result: a JSON object on one line (no newline), its "index" field included. A
// point that fails records its error in the line; run_point throws only when the whole sweep
// cannot go on (a bad spec, an unreadable checkpoint).
using RunPoint = std::function<std::string(int64_t index)>;
using PointDone = std::function<void(int64_t index, const std::string& line)>;

inline void run_points(const std::vector<int64_t>& todo, const RunPoint& run_point,
                       const PointDone& done) {
  for (const int64_t index : todo) done(index, run_point(index));
}

}  // namespace sweep
