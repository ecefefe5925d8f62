// Which point rank 0 of an MPI sweep hands a worker next (tools/sweep/mpi_runner.h). The points
// to run are split, in their order, into one contiguous share per worker; a worker runs its share
// front to back and, once it is used up, takes the later half of the largest share left. So a
// worker runs long runs of consecutive points (a sweep's points come in sharing_order, and a
// point reuses the cached work of the one before it on the same rank), while no worker waits
// when others are slow: at the end the shares are split down to single points.
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <utility>
#include <vector>

namespace sweep {

class PointShares {
 public:
  PointShares(std::vector<int64_t> todo, int workers) : todo_(std::move(todo)) {
    const size_t n = todo_.size();
    const size_t w = static_cast<size_t>(std::max(workers, 1));
    for (size_t i = 0; i < w; ++i) shares_.push_back({i * n / w, (i + 1) * n / w});
  }

  // The next point for worker `worker` (0 to workers-1), or none when every point is handed out.
  std::optional<int64_t> next(int worker) {
    Share& own = shares_.at(static_cast<size_t>(worker));
    if (own.next == own.end) {
      Share& largest = *std::max_element(shares_.begin(), shares_.end(),
                                         [](const Share& a, const Share& b) {
                                           return a.end - a.next < b.end - b.next;
                                         });
      if (largest.next == largest.end) return std::nullopt;
      const size_t middle = largest.next + (largest.end - largest.next) / 2;
      own = {middle, largest.end};
      largest.end = middle;
    }
    return todo_[own.next++];
  }

  // How many points are not handed out yet.
  size_t left() const {
    size_t n = 0;
    for (const Share& share : shares_) n += share.end - share.next;
    return n;
  }

 private:
  struct Share {
    size_t next;  // the share's points are todo_[next, end)
    size_t end;
  };
  std::vector<int64_t> todo_;
  std::vector<Share> shares_;
};

}  // namespace sweep
