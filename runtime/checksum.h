// The checksum of the binary's flatbuffer and segments: FNV-1a 64 (ir/fnv1a.h). It is not
// cryptographic; it catches truncation, bit rot and stray writes, which is what a loader needs.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string_view>

#include "ir/fnv1a.h"

namespace runtime {

using ir::fnv1a64;
using ir::kFnv1a64Basis;

// The largest number of pieces fnv1a64_each hashes side by side.
inline constexpr size_t kFnvLanes = 4;

// out[i] = fnv1a64(pieces[i]) for i < n, n <= kFnvLanes. One FNV-1a chain waits on a multiply
// per byte; up to four independent chains interleaved in one loop keep the multiplier busy,
// about four times the bytes per cycle of one chain.
void fnv1a64_each(const std::string_view* pieces, size_t n, uint64_t* out);

}  // namespace runtime
