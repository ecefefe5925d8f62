// The container of a PyTorch checkpoint (torch.save since torch 1.6): a zip archive whose entries
// all lie in one folder, <archive>/data.pkl, <archive>/data/<key>, <archive>/byteorder, read with
// libzip from a file or from memory. Every entry's declared size is checked before anything is
// allocated for it (docs/pt-reader.md, "Bounds").
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

struct zip;

namespace frontend {

class PtArchive {
 public:
  // Opens the file at `path`, or `bytes` (which must outlive the archive) named `name` in
  // messages. A file in torch's legacy format (a raw pickle or a tar, torch < 1.6) or one that is
  // no zip archive is refused naming the fix. Throws ir::Error.
  static PtArchive open_file(const std::string& path);
  static PtArchive open_buffer(std::string_view bytes, const std::string& name);

  PtArchive(PtArchive&&) noexcept;
  PtArchive& operator=(PtArchive&&) noexcept;
  ~PtArchive();

  const std::string& name() const { return name_; }
  uint64_t file_bytes() const { return file_bytes_; }
  // The archive's folder with its slash ("model/"): entries are named relative to it.
  const std::string& folder() const { return folder_; }
  // The uncompressed size of <folder>/<entry>, or nothing when there is no such entry.
  std::optional<uint64_t> entry_size(const std::string& entry) const;
  // The bytes of <folder>/<entry>, which must exist and hold at most `max_bytes`. Counts towards
  // the archive's total read bound.
  std::vector<unsigned char> read(const std::string& entry, uint64_t max_bytes);

  // "cannot read PyTorch checkpoint '<name>'": the start of every message about this file.
  std::string where() const;
  std::string where(const std::string& entry) const;

 private:
  PtArchive(zip* archive, std::string name, uint64_t file_bytes);
  void find_folder();
  std::optional<uint64_t> index_of(const std::string& entry) const;

  zip* archive_ = nullptr;
  std::string name_;
  uint64_t file_bytes_ = 0;
  uint64_t read_bytes_ = 0;
  std::string folder_;
};

// An entry's uncompressed bytes may be at most this many times its compressed size (DEFLATE;
// torch.save itself stores entries uncompressed), and all entries read together at most this many
// times the file's size: a zip bomb is refused before it is inflated.
constexpr uint64_t kMaxPtInflateRatio = 100;

}  // namespace frontend
