#include "tools/sweep/results_file.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <fstream>
#include <optional>
#include <sstream>

#include <fmt/core.h>

#include "ir/atomic_file.h"
#include "ir/error.h"

namespace sweep {
namespace {

std::string read_all(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ir::Error("cannot read " + path);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

// The lines of `text`; `torn` set when the last has no newline (it is left out).
std::vector<std::string> split_lines(const std::string& text, bool& torn) {
  std::vector<std::string> lines;
  size_t start = 0;
  while (start < text.size()) {
    const size_t end = text.find('\n', start);
    if (end == std::string::npos) {
      torn = true;
      break;
    }
    lines.push_back(text.substr(start, end - start));
    start = end + 1;
  }
  return lines;
}

std::optional<nlohmann::json> parsed(const std::string& line) {
  try {
    return nlohmann::json::parse(line);
  } catch (const nlohmann::json::parse_error&) {
    return std::nullopt;
  }
}

}  // namespace

std::string times_path(const std::string& results) {
  const std::string stem =
      results.ends_with(".jsonl") ? results.substr(0, results.size() - 6) : results;
  return stem + ".times.jsonl";
}

std::string header_line(const nlohmann::json& spec) {
  return nlohmann::json{{"sweep", spec}}.dump();
}

ResultsFile read_results(const std::string& path, int64_t points) {
  ResultsFile out;
  const std::vector<std::string> lines = split_lines(read_all(path), out.torn);
  if (lines.empty()) {
    if (out.torn) return out;  // the header itself was torn: nothing was done
    throw ir::Error(path + " is empty, not a sweep's results file");
  }
  const std::optional<nlohmann::json> head = parsed(lines.front());
  if (!head || !head->is_object() || !head->contains("sweep"))
    throw ir::Error(path + " is not a sweep's results file: its first line is not {\"sweep\": "
                    "SPEC}; give another --results");
  out.spec = (*head)["sweep"];
  for (size_t i = 1; i < lines.size(); ++i) {
    const std::optional<nlohmann::json> j = parsed(lines[i]);
    const bool last = i + 1 == lines.size() && !out.torn;
    if (!j || !j->is_object() || !j->contains("index") || !(*j)["index"].is_number_integer()) {
      // A line cut where a newline followed it cannot be told from a bad one unless it is last.
      if (last) {
        out.torn = true;
        continue;
      }
      throw ir::Error(fmt::format("{} line {} is not a point's result (a JSON object with an "
                                  "\"index\"); remove the file or give --force to start again",
                                  path, i + 1));
    }
    const int64_t index = (*j)["index"].get<int64_t>();
    if (index < 0 || index >= points)
      throw ir::Error(fmt::format("{} line {} has the index {}, outside this sweep's {} points",
                                  path, i + 1, index, points));
    if (!out.lines.emplace(index, lines[i]).second)
      throw ir::Error(fmt::format("{} line {} repeats the point {}", path, i + 1, index));
  }
  return out;
}

std::map<int64_t, std::string> read_times(const std::string& path) {
  std::map<int64_t, std::string> out;
  std::ifstream in(path, std::ios::binary);
  if (!in) return out;
  std::stringstream text;
  text << in.rdbuf();
  bool torn = false;
  for (const std::string& line : split_lines(text.str(), torn)) {
    const std::optional<nlohmann::json> j = parsed(line);
    if (j && j->is_object() && j->contains("index") && (*j)["index"].is_number_integer())
      out.emplace((*j)["index"].get<int64_t>(), line);
  }
  return out;
}

void write_sorted(const std::string& path, const std::string& header,
                  const std::map<int64_t, std::string>& lines) {
  ir::write_file_atomically(path, [&](std::ostream& out) {
    if (!header.empty()) out << header << '\n';
    for (const auto& [index, line] : lines) out << line << '\n';
  });
}

LineAppender::LineAppender(const std::string& path) : path_(path) {
  fd_ = ::open(path.c_str(), O_WRONLY | O_APPEND | O_CREAT | O_CLOEXEC, 0644);
  if (fd_ < 0) throw ir::Error("cannot append to " + path + ": " + std::strerror(errno));
}

LineAppender::~LineAppender() {
  if (fd_ >= 0) ::close(fd_);
}

void LineAppender::append(const std::string& line) {
  const std::string bytes = line + "\n";
  size_t written = 0;
  while (written < bytes.size()) {
    const ssize_t n = ::write(fd_, bytes.data() + written, bytes.size() - written);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) throw ir::Error("cannot append to " + path_ + ": " + std::strerror(errno));
    written += static_cast<size_t>(n);
  }
  ::fdatasync(fd_);
}

}  // namespace sweep
