// The child process that reads a NIR file (nir_sandbox.h), and the byte stream its answer comes
// back in: one tag byte, then for 'F' the encoded File, for 'E' (an ir::Error) or 'X' (any other
// exception) the message, for 'M' (out of memory) nothing. Integers are 64-bit in the machine's
// byte order (parent and child are the same executable); doubles are copied bit for bit.
#include "compiler/frontend/nir_sandbox.h"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <new>
#include <string>
#include <utility>
#include <vector>

#include "ir/error.h"

namespace frontend::nir {
namespace {

constexpr uint64_t kGiB = uint64_t{1} << 30;
const char* const kReexportHint = "; the file is damaged or not a NIR file - export it again (nir.write)";

// --- the stream --------------------------------------------------------------------------------

void put_u64(std::string& out, uint64_t v) { out.append(reinterpret_cast<const char*>(&v), sizeof v); }
void put_string(std::string& out, const std::string& s) {
  put_u64(out, s.size());
  out += s;
}

void put_node(std::string& out, const Node& node) {
  put_string(out, node.name);
  put_string(out, node.type);
  put_u64(out, node.params.size());
  for (const auto& [key, param] : node.params) {
    put_string(out, key);
    out += param.text ? '\1' : '\0';
    if (param.text) put_string(out, *param.text);
    out += static_cast<char>(param.tensor.dtype);
    put_u64(out, param.tensor.shape.size());
    for (const int64_t d : param.tensor.shape) put_u64(out, static_cast<uint64_t>(d));
    put_u64(out, param.tensor.data.size());
    out.append(reinterpret_cast<const char*>(param.tensor.data.data()),
               param.tensor.data.size() * sizeof(double));
  }
  put_u64(out, node.nodes.size());
  for (const Node& child : node.nodes) put_node(out, child);
  put_u64(out, node.edges.size());
  for (const auto& [source, target] : node.edges) {
    put_string(out, source);
    put_string(out, target);
  }
}

class StreamReader {
 public:
  StreamReader(std::string_view bytes, const std::string& path) : bytes_(bytes), path_(path) {}

  [[noreturn]] void fail(const std::string& what) const {
    throw ir::Error("cannot read NIR file '" + path_ + "': the reader's child process sent a damaged "
                    "answer (" + what + " at byte " + std::to_string(at_) + " of " +
                    std::to_string(bytes_.size()) + ")");
  }
  size_t left() const { return bytes_.size() - at_; }
  std::string_view take(uint64_t n, const char* what) {
    if (n > left()) fail(std::string(what) + " runs past the end");
    const std::string_view part = bytes_.substr(at_, static_cast<size_t>(n));
    at_ += static_cast<size_t>(n);
    return part;
  }
  uint64_t u64(const char* what) {
    uint64_t v = 0;
    std::memcpy(&v, take(sizeof v, what).data(), sizeof v);
    return v;
  }
  uint8_t byte(const char* what) { return static_cast<uint8_t>(take(1, what)[0]); }
  std::string string(const char* what) { return std::string(take(u64(what), what)); }

  // `depth`: 1 for the root graph; a leaf may sit one below the deepest NIRGraph.
  Node node(int depth) {
    if (depth > kMaxNesting + 1) fail("nodes nested deeper than " + std::to_string(kMaxNesting + 1));
    Node n;
    n.name = string("a node's name");
    n.type = string("a node's type");
    for (uint64_t i = 0, count = u64("the parameter count"); i < count; ++i) {
      std::string key = string("a parameter's name");
      Param p;
      const uint8_t has_text = byte("a parameter's text flag");
      if (has_text > 1) fail("a text flag of " + std::to_string(has_text));
      if (has_text) p.text = string("a parameter's text");
      const uint8_t dtype = byte("a parameter's dtype");
      if (dtype > static_cast<uint8_t>(ir::DType::i64)) fail("dtype " + std::to_string(dtype));
      p.tensor.dtype = static_cast<ir::DType>(dtype);
      const uint64_t rank = u64("a parameter's rank");
      if (rank > left() / sizeof(uint64_t)) fail("a rank of " + std::to_string(rank));
      for (uint64_t r = 0; r < rank; ++r) {
        const uint64_t d = u64("a dimension");
        if (d > static_cast<uint64_t>(kMaxDatasetElements)) fail("a dimension of " + std::to_string(d));
        p.tensor.shape.push_back(static_cast<int64_t>(d));
      }
      const uint64_t values = u64("a parameter's value count");
      if (values > left() / sizeof(double)) fail(std::to_string(values) + " values");
      p.tensor.data.resize(static_cast<size_t>(values));
      if (values > 0) std::memcpy(p.tensor.data.data(), take(values * sizeof(double), "values").data(),
                                  values * sizeof(double));
      if (!n.params.emplace(std::move(key), std::move(p)).second) fail("a repeated parameter");
    }
    for (uint64_t i = 0, count = u64("the node count"); i < count; ++i) n.nodes.push_back(node(depth + 1));
    for (uint64_t i = 0, count = u64("the edge count"); i < count; ++i) {
      std::string source = string("an edge's source");
      n.edges.emplace_back(std::move(source), string("an edge's target"));
    }
    return n;
  }

 private:
  std::string_view bytes_;
  const std::string& path_;
  size_t at_ = 0;
};

// --- the child ---------------------------------------------------------------------------------

bool write_all(int fd, std::string_view bytes) {
  while (!bytes.empty()) {
    const ssize_t n = write(fd, bytes.data(), bytes.size());
    if (n < 0) {
      if (errno == EINTR) continue;
      return false;
    }
    bytes.remove_prefix(static_cast<size_t>(n));
  }
  return true;
}

[[noreturn]] void run_child(int fd, const std::function<File()>& read, int seconds, uint64_t memory_bytes) {
  signal(SIGPIPE, SIG_IGN);  // a parent gone away: write fails and the child ends
  signal(SIGALRM, SIG_DFL);  // the time limits end the child, whatever the parent installed
  signal(SIGXCPU, SIG_DFL);
  sigset_t limits;
  sigemptyset(&limits);
  sigaddset(&limits, SIGALRM);
  sigaddset(&limits, SIGXCPU);
  sigprocmask(SIG_UNBLOCK, &limits, nullptr);
  const int null = open("/dev/null", O_RDWR);
  if (null >= 0) {  // nothing HDF5 (or a sanitizer) prints reaches the user
    dup2(null, STDOUT_FILENO);
    dup2(null, STDERR_FILENO);
    if (null > STDERR_FILENO) close(null);
  }
  const rlimit cpu{static_cast<rlim_t>(seconds), static_cast<rlim_t>(seconds) + 1};
  setrlimit(RLIMIT_CPU, &cpu);
  alarm(static_cast<unsigned>(seconds));
  if (memory_bytes > 0) {
    const rlimit as{static_cast<rlim_t>(memory_bytes), static_cast<rlim_t>(memory_bytes)};
    setrlimit(RLIMIT_AS, &as);
  }
  std::string answer;
  try {
    const File file = read();
    answer = "F" + encode_file(file);
  } catch (const ir::Error& e) {
    answer = std::string("E") + e.what();
  } catch (const std::bad_alloc&) {
    answer = "M";
  } catch (const std::exception& e) {
    answer = std::string("X") + e.what();
  } catch (...) {
    answer = "X(not a std::exception)";
  }
  _exit(write_all(fd, answer) ? 0 : 3);
}

// --- the parent --------------------------------------------------------------------------------

std::string signal_name(int sig) {
  switch (sig) {
    case SIGSEGV: return "SIGSEGV";
    case SIGBUS: return "SIGBUS";
    case SIGABRT: return "SIGABRT";
    case SIGFPE: return "SIGFPE";
    case SIGILL: return "SIGILL";
    case SIGKILL: return "SIGKILL";
    case SIGTERM: return "SIGTERM";
    case SIGXCPU: return "SIGXCPU";
    case SIGALRM: return "SIGALRM";
    default: return "signal " + std::to_string(sig);
  }
}

std::string gib(uint64_t bytes) {
  char text[32];
  std::snprintf(text, sizeof text, "%.1f GiB", static_cast<double>(bytes) / static_cast<double>(kGiB));
  return text;
}

int reap(pid_t pid) {
  int status = 0;
  while (waitpid(pid, &status, 0) < 0)
    if (errno != EINTR) return -1;
  return status;
}

class Fd {
 public:
  explicit Fd(int fd) : fd_(fd) {}
  Fd(const Fd&) = delete;
  Fd& operator=(const Fd&) = delete;
  ~Fd() {
    if (fd_ >= 0) close(fd_);
  }
  int get() const { return fd_; }

 private:
  int fd_;
};

}  // namespace

uint64_t child_memory_limit(uint64_t file_bytes) {
  const uint64_t largest = 2 * 8 * static_cast<uint64_t>(kMaxDatasetElements);
  const uint64_t held = file_bytes > (uint64_t{1} << 58) ? (uint64_t{1} << 62) : 2 * 8 * file_bytes;
  return 2 * kGiB + largest + held;
}

std::string encode_file(const File& file) {
  std::string out;
  put_string(out, file.version);
  put_node(out, file.graph);
  return out;
}

File decode_file(std::string_view bytes, const std::string& path) {
  StreamReader in(bytes, path);
  File file;
  file.path = path;
  file.version = in.string("the version");
  file.graph = in.node(1);
  if (in.left() != 0) in.fail(std::to_string(in.left()) + " bytes after the File");
  return file;
}

File read_in_child(const std::string& path, const std::function<File()>& read, int seconds,
                   uint64_t memory_bytes) {
  const std::string where = "cannot read NIR file '" + path + "': ";
  int fds[2];
  if (pipe2(fds, O_CLOEXEC) < 0)
    throw ir::Error(where + "cannot make a pipe to its reader process: " + std::strerror(errno));
  const pid_t pid = fork();
  if (pid < 0) {
    const int error = errno;
    close(fds[0]);
    close(fds[1]);
    throw ir::Error(where + "cannot start its reader process: " + std::strerror(error));
  }
  if (pid == 0) {
    close(fds[0]);
    run_child(fds[1], read, seconds, memory_bytes);
  }
  close(fds[1]);
  const Fd pipe_in(fds[0]);

  // Read while the child writes (a pipe holds 64 KiB), until it closes its end or the deadline.
  // The answer is bounded by the child's memory (or, unlimited, by the reader's limits).
  const uint64_t max_answer = memory_bytes > 0 ? memory_bytes : uint64_t{1} << 40;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(seconds + 10);
  std::string answer;
  std::vector<char> buffer(1 << 16);
  bool timed_out = false, too_long = false, broken = false;
  int read_error = 0;
  for (;;) {
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
        deadline - std::chrono::steady_clock::now()).count();
    if (left <= 0) {
      timed_out = true;
      break;
    }
    pollfd ready{pipe_in.get(), POLLIN, 0};
    const int r = poll(&ready, 1, static_cast<int>(std::min<long long>(left, 1000)));
    if (r < 0 && errno != EINTR) {
      read_error = errno;
      broken = true;
      break;
    }
    if (r <= 0) continue;
    const ssize_t n = ::read(pipe_in.get(), buffer.data(), buffer.size());
    if (n < 0) {
      if (errno == EINTR || errno == EAGAIN) continue;
      read_error = errno;
      broken = true;
      break;
    }
    if (n == 0) break;
    if (answer.size() + static_cast<uint64_t>(n) > max_answer) {
      too_long = true;
      break;
    }
    answer.append(buffer.data(), static_cast<size_t>(n));
  }
  if (timed_out || too_long || broken) kill(pid, SIGKILL);
  const int status = reap(pid);
  const int wait_error = errno;

  const std::string time_limit =
      "did not finish within " + std::to_string(seconds) +
      " s, the reader's time limit (NEUROTILE_NIR_READ_SECONDS sets another)" + kReexportHint;
  if (timed_out) throw ir::Error(where + "the HDF5 library " + time_limit);
  if (too_long) throw ir::Error(where + "its reader process answered more than " + gib(max_answer) + kReexportHint);
  if (broken) throw ir::Error(where + "cannot read its reader process's answer: " + std::strerror(read_error));
  if (status < 0) throw ir::Error(where + "cannot wait for its reader process: " + std::strerror(wait_error));
  if (WIFSIGNALED(status)) {
    const int sig = WTERMSIG(status);
    if (sig == SIGXCPU || sig == SIGALRM) throw ir::Error(where + "the HDF5 library " + time_limit);
    throw ir::Error(where + "the HDF5 library crashed (" + signal_name(sig) + ") reading it" + kReexportHint);
  }
  const int code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  if (code != 0 || answer.empty())
    throw ir::Error(where + "the HDF5 library stopped the reader process (exit status " +
                    std::to_string(code) + ") reading it" + kReexportHint);
  const std::string_view body = std::string_view(answer).substr(1);
  switch (answer[0]) {
    case 'F': return decode_file(body, path);
    case 'E': throw ir::Error(std::string(body));
    case 'M':
      throw ir::Error(where + "reading it ran out of " +
                      (memory_bytes > 0 ? "the reader's " + gib(memory_bytes) + " memory limit"
                                        : std::string("memory")) +
                      kReexportHint);
    case 'X': throw ir::Error(where + "the reader failed: " + std::string(body));
    default: StreamReader(answer, path).fail("an answer tagged " + std::to_string(answer[0]));
  }
}

}  // namespace frontend::nir
