// Reading a NIR file in a child process. HDF5 (Debian's libhdf5 1.10.8) is not safe on untrusted
// files: on some malformed ones it crashes, loops forever or allocates terabytes inside the
// library, before the reader's own checks can turn them away (fuzz/regressions/nir_hdf5/README.md).
// So read_nir forks: the child reads the file with the in-process reader under a time and memory
// limit, with its stderr on /dev/null, and sends back the File (or the ir::Error's message)
// through a pipe; whatever HDF5 does to the child becomes an ir::Error in the parent
// (docs/nir-file.md).
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <string_view>

#include "compiler/frontend/nir_file.h"

namespace frontend::nir {

// The child's CPU and wall-clock time limit (seconds); NEUROTILE_NIR_READ_SECONDS (1 .. 86400;
// unset or empty: this) overrides it.
inline constexpr int kChildSeconds = 120;

// The child's address-space limit for a file of `file_bytes` bytes: 2 GiB for the process itself
// and HDF5, twice the largest dataset as doubles (8 x kMaxDatasetElements: once in the File, once
// in HDF5's conversion buffer), and twice everything the file can hold as doubles (8 bytes per
// file byte: once in the File, once serialised). 4 GiB for a small file. Not applied under
// AddressSanitizer, which reserves terabytes of address space.
uint64_t child_memory_limit(uint64_t file_bytes);

// The File as bytes (every field of it but `path`) and back. decode_file checks the bytes as
// untrusted: every length against the bytes left, the dtypes, the nesting (at most kMaxNesting
// NIRGraphs and their leaves), no trailing bytes; it throws ir::Error naming `path` otherwise.
std::string encode_file(const File& file);
File decode_file(std::string_view bytes, const std::string& path);

// Runs `read` in a child process limited to `seconds` of CPU and wall-clock time and
// `memory_bytes` of address space (0: unlimited), and returns its File with `path` set. An
// ir::Error the child throws is rethrown with its message; a crash, a kill, a timeout, running
// out of memory or an unreadable answer is an ir::Error naming `path`, what happened and the fix.
File read_in_child(const std::string& path, const std::function<File()>& read, int seconds,
                   uint64_t memory_bytes);

}  // namespace frontend::nir
