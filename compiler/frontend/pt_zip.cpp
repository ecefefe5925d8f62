// Reading a PyTorch checkpoint's zip archive with libzip: which folder it is, how large each entry
// says it is, and its bytes, checked against the file's size before anything is allocated.
#include "compiler/frontend/pt_zip.h"

#include <fmt/format.h>
#include <zip.h>

#include <array>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <utility>

#include "ir/error.h"

namespace frontend {
namespace {

const char* const kSaveHint =
    "save it again with torch >= 1.6 as torch.save(model.state_dict(), path), or export it to "
    "safetensors with models/torch/export.py";

std::string where_of(const std::string& name) {
  return "cannot read PyTorch checkpoint '" + name + "'";
}

std::string libzip_message(int code) {
  zip_error_t error;
  zip_error_init_with_code(&error, code);
  std::string message = zip_error_strerror(&error);
  zip_error_fini(&error);
  return message;
}

// The legacy format (torch < 1.6, or _use_new_zipfile_serialization=False): a pickle stream that
// starts with PROTO, or a tar archive ("ustar" at offset 257). Refused before libzip sees it.
void refuse_legacy(const unsigned char* head, size_t size, const std::string& name) {
  if (size >= 2 && std::memcmp(head, "PK", 2) == 0) return;
  if (size >= 1 && head[0] == 0x80)
    throw ir::Error(where_of(name) + ": it is in torch's legacy format (a bare pickle stream, "
                                     "written by torch < 1.6 or with "
                                     "_use_new_zipfile_serialization=False), which neurotile does "
                                     "not read; " + kSaveHint);
  if (size >= 262 && std::memcmp(head + 257, "ustar", 5) == 0)
    throw ir::Error(where_of(name) + ": it is in torch's legacy tar format (torch < 1.6), which "
                                     "neurotile does not read; " + kSaveHint);
  throw ir::Error(where_of(name) + ": it is not a zip archive (it does not start with \"PK\"), so "
                                   "it is not a checkpoint written by torch.save; " + kSaveHint);
}

}  // namespace

PtArchive::PtArchive(zip* archive, std::string name, uint64_t file_bytes)
    : archive_(archive), name_(std::move(name)), file_bytes_(file_bytes) {}

PtArchive::PtArchive(PtArchive&& other) noexcept
    : archive_(std::exchange(other.archive_, nullptr)),
      name_(std::move(other.name_)),
      file_bytes_(other.file_bytes_),
      read_bytes_(other.read_bytes_),
      folder_(std::move(other.folder_)) {}

PtArchive& PtArchive::operator=(PtArchive&& other) noexcept {
  if (this != &other) {
    if (archive_) zip_discard(archive_);
    archive_ = std::exchange(other.archive_, nullptr);
    name_ = std::move(other.name_);
    file_bytes_ = other.file_bytes_;
    read_bytes_ = other.read_bytes_;
    folder_ = std::move(other.folder_);
  }
  return *this;
}

PtArchive::~PtArchive() {
  if (archive_) zip_discard(archive_);
}

PtArchive PtArchive::open_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in)
    throw ir::Error(where_of(path) + ": the file cannot be opened; check the path");
  std::array<unsigned char, 512> head{};
  in.read(reinterpret_cast<char*>(head.data()), head.size());
  refuse_legacy(head.data(), static_cast<size_t>(in.gcount()), path);
  std::error_code ec;
  const uint64_t bytes = std::filesystem::file_size(path, ec);
  if (ec) throw ir::Error(where_of(path) + ": its size cannot be read (" + ec.message() + ")");
  int code = 0;
  zip* archive = zip_open(path.c_str(), ZIP_RDONLY | ZIP_CHECKCONS, &code);
  if (!archive)
    throw ir::Error(where_of(path) + ": it is not a readable zip archive (libzip: " +
                    libzip_message(code) + "); the file is damaged or truncated - " + kSaveHint);
  PtArchive result(archive, path, bytes);
  result.find_folder();
  return result;
}

PtArchive PtArchive::open_buffer(std::string_view bytes, const std::string& name) {
  refuse_legacy(reinterpret_cast<const unsigned char*>(bytes.data()), bytes.size(), name);
  zip_error_t error;
  zip_error_init(&error);
  zip_source_t* source = zip_source_buffer_create(bytes.data(), bytes.size(), 0, &error);
  if (!source) {
    const std::string message = zip_error_strerror(&error);
    zip_error_fini(&error);
    throw ir::Error(where_of(name) + ": libzip cannot take it (" + message + ")");
  }
  zip* archive = zip_open_from_source(source, ZIP_RDONLY | ZIP_CHECKCONS, &error);
  if (!archive) {
    const std::string message = zip_error_strerror(&error);
    zip_error_fini(&error);
    zip_source_free(source);
    throw ir::Error(where_of(name) + ": it is not a readable zip archive (libzip: " + message +
                    "); the file is damaged or truncated - " + kSaveHint);
  }
  zip_error_fini(&error);
  PtArchive result(archive, name, bytes.size());
  result.find_folder();
  return result;
}

// torch names every entry <archive>/...; the folder is the one holding data.pkl.
void PtArchive::find_folder() {
  const zip_int64_t count = zip_get_num_entries(archive_, 0);
  bool torchscript = false;
  for (zip_int64_t i = 0; i < count; ++i) {
    const char* entry = zip_get_name(archive_, static_cast<zip_uint64_t>(i), 0);
    if (!entry) continue;
    const std::string_view s(entry);
    const size_t slash = s.find('/');
    if (slash == std::string_view::npos) continue;
    const std::string_view rest = s.substr(slash + 1);
    if (rest == "data.pkl") {
      folder_ = std::string(s.substr(0, slash + 1));
      break;
    }
    if (rest == "constants.pkl" || rest.substr(0, 5) == "code/") torchscript = true;
  }
  if (!folder_.empty()) return;
  if (torchscript)
    throw ir::Error(where() + ": it is a TorchScript archive (torch.jit.save), whose weights sit "
                              "in code neurotile does not run; " + kSaveHint);
  throw ir::Error(where() + ": the zip archive has no <folder>/data.pkl entry, so it was not "
                            "written by torch.save; " + kSaveHint);
}

std::string PtArchive::where() const { return where_of(name_); }

std::string PtArchive::where(const std::string& entry) const {
  return where() + ", entry '" + folder_ + entry + "'";
}

std::optional<uint64_t> PtArchive::index_of(const std::string& entry) const {
  const zip_int64_t index = zip_name_locate(archive_, (folder_ + entry).c_str(), 0);
  if (index < 0) return std::nullopt;
  return static_cast<uint64_t>(index);
}

std::optional<uint64_t> PtArchive::entry_size(const std::string& entry) const {
  const std::optional<uint64_t> index = index_of(entry);
  if (!index) return std::nullopt;
  zip_stat_t stat;
  zip_stat_init(&stat);
  if (zip_stat_index(archive_, *index, 0, &stat) != 0 || !(stat.valid & ZIP_STAT_SIZE))
    throw ir::Error(where(entry) + ": its size cannot be read (the zip directory is damaged)");
  return stat.size;
}

std::vector<unsigned char> PtArchive::read(const std::string& entry, uint64_t max_bytes) {
  const std::optional<uint64_t> index = index_of(entry);
  if (!index) throw ir::Error(where(entry) + ": there is no such entry; the file is damaged");
  zip_stat_t stat;
  zip_stat_init(&stat);
  const zip_uint64_t wanted = ZIP_STAT_SIZE | ZIP_STAT_COMP_SIZE | ZIP_STAT_COMP_METHOD;
  if (zip_stat_index(archive_, *index, 0, &stat) != 0 || (stat.valid & wanted) != wanted)
    throw ir::Error(where(entry) + ": its sizes cannot be read (the zip directory is damaged)");
  if (stat.valid & ZIP_STAT_ENCRYPTION_METHOD && stat.encryption_method != ZIP_EM_NONE)
    throw ir::Error(where(entry) + ": it is encrypted; torch.save writes no encrypted entries");
  const uint64_t size = stat.size;
  if (stat.comp_method == ZIP_CM_STORE) {
    if (size != stat.comp_size || size > file_bytes_)
      throw ir::Error(fmt::format("{}: it declares {} bytes stored in {}, in a file of {} bytes; "
                                  "the zip directory is damaged",
                                  where(entry), size, stat.comp_size, file_bytes_));
  } else if (stat.comp_method == ZIP_CM_DEFLATE) {
    if (stat.comp_size > file_bytes_ || size / kMaxPtInflateRatio > stat.comp_size)
      throw ir::Error(fmt::format(
          "{}: it declares {} bytes inflated from {} compressed, beyond the reader's limit of {} "
          "times (a zip bomb, or a damaged directory); torch.save stores entries uncompressed - {}",
          where(entry), size, stat.comp_size, kMaxPtInflateRatio, kSaveHint));
  } else {
    throw ir::Error(fmt::format("{}: it is compressed with zip method {}, which neurotile does not "
                                "read (only stored and deflated entries); {}",
                                where(entry), stat.comp_method, kSaveHint));
  }
  if (size > max_bytes)
    throw ir::Error(fmt::format("{}: it holds {} bytes, more than the {} expected", where(entry),
                                size, max_bytes));
  uint64_t total_limit = 0;
  if (__builtin_mul_overflow(kMaxPtInflateRatio, file_bytes_, &total_limit))
    total_limit = UINT64_MAX;
  if (size > total_limit - read_bytes_)
    throw ir::Error(fmt::format("{}: the entries read so far and this one hold more than {} times "
                                "the file's {} bytes (entries overlap, or a zip bomb); {}",
                                where(entry), kMaxPtInflateRatio, file_bytes_, kSaveHint));
  read_bytes_ += size;

  zip_file_t* file = zip_fopen_index(archive_, *index, 0);
  if (!file)
    throw ir::Error(where(entry) + ": it cannot be opened (libzip: " +
                    zip_error_strerror(zip_get_error(archive_)) + "); the file is damaged");
  std::vector<unsigned char> bytes(static_cast<size_t>(size));
  zip_int64_t got = size ? zip_fread(file, bytes.data(), size) : 0;
  unsigned char extra = 0;
  // One more byte: the stream must end where the directory says (libzip checks the CRC there).
  const zip_int64_t beyond = got == static_cast<zip_int64_t>(size) ? zip_fread(file, &extra, 1) : 0;
  std::string problem;
  if (got < 0 || beyond < 0) problem = zip_error_strerror(zip_file_get_error(file));
  zip_fclose(file);
  if (!problem.empty())
    throw ir::Error(where(entry) + ": its bytes cannot be read (libzip: " + problem +
                    "); the file is damaged or truncated");
  if (got != static_cast<zip_int64_t>(size) || beyond != 0)
    throw ir::Error(fmt::format("{}: it holds {} bytes where the zip directory says {}; the file "
                                "is damaged or truncated",
                                where(entry), got, size));
  return bytes;
}

}  // namespace frontend
