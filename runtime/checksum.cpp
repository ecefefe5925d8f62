#include "runtime/checksum.h"

#include <algorithm>

#include "ir/error.h"

namespace runtime {
namespace {

// Advances K chains over `length` bytes of each piece from `at`.
template <size_t K>
void advance(const unsigned char* const* data, size_t at, size_t length, uint64_t* state) {
  uint64_t h[K];
  for (size_t k = 0; k < K; ++k) h[k] = state[k];
  for (size_t i = at; i < at + length; ++i)
    for (size_t k = 0; k < K; ++k) h[k] = (h[k] ^ data[k][i]) * ir::kFnv1a64Prime;
  for (size_t k = 0; k < K; ++k) state[k] = h[k];
}

}  // namespace

void fnv1a64_each(const std::string_view* pieces, size_t n, uint64_t* out) {
  if (n > kFnvLanes)
    throw ir::Error("fnv1a64_each hashes at most " + std::to_string(kFnvLanes) + " pieces, not " +
                    std::to_string(n));
  // The unfinished pieces, shortest first; each round runs them all to the shortest's end.
  size_t order[kFnvLanes];
  for (size_t i = 0; i < n; ++i) order[i] = i;
  std::sort(order, order + n,
            [&](size_t a, size_t b) { return pieces[a].size() < pieces[b].size(); });
  size_t done = 0, at = 0;
  const unsigned char* data[kFnvLanes];
  uint64_t state[kFnvLanes];
  for (size_t i = 0; i < n; ++i) {
    data[i] = reinterpret_cast<const unsigned char*>(pieces[order[i]].data());
    state[i] = ir::kFnv1a64Basis;
  }
  while (done < n) {
    const size_t end = pieces[order[done]].size(), length = end - at;
    switch (n - done) {
      case 4: advance<4>(data + done, at, length, state + done); break;
      case 3: advance<3>(data + done, at, length, state + done); break;
      case 2: advance<2>(data + done, at, length, state + done); break;
      default: advance<1>(data + done, at, length, state + done); break;
    }
    at = end;
    while (done < n && pieces[order[done]].size() == end) {
      out[order[done]] = state[done];
      ++done;
    }
  }
}

}  // namespace runtime
