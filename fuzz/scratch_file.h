// Fuzz inputs as files, for the readers that take a path (read_safetensors, load_observation,
// WordPiece::load): one file per name in a folder of its own under $TMPDIR (else /dev/shm, else
// /tmp), made on first use and removed when the process exits.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

namespace fuzz {

// The folder, created on the first call.
const std::string& scratch_folder();

// Writes bytes[0, size) to <scratch_folder()>/<name>, replacing what was there, and returns its
// path. Aborts when the file cannot be written (the machine, not the input, is at fault).
std::string write_scratch_file(const std::string& name, const uint8_t* bytes, size_t size);

}  // namespace fuzz
