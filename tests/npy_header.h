// The header numpy.save writes (numpy/lib/format.py) for a dtype descr ("<f8", "|u1") and a
// shape ("(2, 3)", "(5,)", "()"), format version `major` (1: a 2-byte header length, 2 and 3: 4
// bytes): the dict, padded with spaces so that the data starts at a multiple of 64 bytes, ended
// by a newline. The npy tests and the npy fuzz target's seeds build their files with it.
#pragma once

#include <cstddef>
#include <string>

namespace testing_helpers {

inline std::string npy_header(const std::string& descr, const std::string& shape, int major = 1,
                              bool fortran = false) {
  std::string dict = "{'descr': '" + descr + "', 'fortran_order': " + (fortran ? "True" : "False") +
                     ", 'shape': " + shape + ", }";
  const size_t length_bytes = major == 1 ? 2 : 4;
  const size_t fixed = 6 + 2 + length_bytes;  // magic, version, header length
  while ((fixed + dict.size() + 1) % 64 != 0) dict += ' ';
  dict += '\n';
  std::string out = "\x93NUMPY";
  out += static_cast<char>(major);
  out += '\0';
  for (size_t k = 0; k < length_bytes; ++k) out += static_cast<char>((dict.size() >> (8 * k)) & 0xff);
  return out + dict;
}

}  // namespace testing_helpers
