// A sweep's results file (docs/design-space.md, "Results file"): JSON lines, the first
// {"sweep": SPEC} (the spec as given), then one line per finished point, each with its "index".
// Lines are appended as points finish (one write each, flushed), so a crash loses at most the
// line being written; a rerun reads back what is there, ignoring a torn last line, and the
// finished file is rewritten sorted by index, the same bytes as a run never interrupted.
// Timings, which differ run to run, go to a side file beside it (FILE.times.jsonl).
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace sweep {

struct ResultsFile {
  nlohmann::json spec;                    // of the first line
  std::map<int64_t, std::string> lines;   // by index, each without its newline
  bool torn = false;                      // a last line was cut off (and ignored)
};

// The side file of `results`: "<results without .jsonl>.times.jsonl".
std::string times_path(const std::string& results);

// The first line of a results file for `spec`.
std::string header_line(const nlohmann::json& spec);

// Reads `path`. Throws ir::Error for a file whose first line is not a sweep header, a line before
// the last that is not a point's JSON object with an integer "index" in [0, points), or an index
// twice (naming the line).
ResultsFile read_results(const std::string& path, int64_t points);

// The lines of a times side file by index (bad or torn lines ignored: timings are advisory).
std::map<int64_t, std::string> read_times(const std::string& path);

// Writes `header` and `lines` (sorted by index), one a line, through a temporary file renamed over
// `path`.
void write_sorted(const std::string& path, const std::string& header,
                  const std::map<int64_t, std::string>& lines);

// An append-only file: each line one write() of the line and its newline, then fdatasync.
class LineAppender {
 public:
  explicit LineAppender(const std::string& path);
  ~LineAppender();
  LineAppender(const LineAppender&) = delete;
  LineAppender& operator=(const LineAppender&) = delete;
  void append(const std::string& line);

 private:
  std::string path_;
  int fd_ = -1;
};

}  // namespace sweep
