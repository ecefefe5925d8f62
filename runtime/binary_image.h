// The bytes of a binary file, mapped read-only into memory (docs/binary-format.md, "Loading"):
// the loader checks and decodes from them, and a program that keeps weights in their stored form
// (runtime/stored_tensor.h) reads those weights from them for as long as it lives. Pages are read
// from the file as they are touched and belong to the page cache, so the mapping costs no copy.
#pragma once

#include <cstddef>
#include <string>
#include <string_view>

namespace runtime {

class BinaryImage {
 public:
  // Maps the file at `path`. Throws ir::Error naming the path when it cannot be opened or read.
  explicit BinaryImage(const std::string& path);
  ~BinaryImage();
  BinaryImage(const BinaryImage&) = delete;
  BinaryImage& operator=(const BinaryImage&) = delete;

  std::string_view bytes() const { return {data_, size_}; }

 private:
  const char* data_ = nullptr;
  size_t size_ = 0;
  bool mapped_ = false;
};

}  // namespace runtime
