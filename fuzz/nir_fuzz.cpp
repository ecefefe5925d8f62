// Fuzz target: the NIR reader (compiler/frontend/nir_file.h) on a file image in memory
// (read_nir_image), then the lowering of every file it accepts (lower_nir, docs/nir.md) with a
// step dt, so what the reader lets through reaches the lowering's checks and the IR verifier.
// The refusals of both are ir::Error.
//
// HDF5 (the distribution's library, not instrumented) crashes, loops or allocates without bound
// on some damaged files before the reader's checks can turn them away; neurotile reads files in a
// child process for that (compiler/frontend/nir_sandbox.h, fuzz/regressions/nir_hdf5/). So each
// input is first read by a forked reader process (below): an input the reader does not survive is
// HDF5's and the child process's to answer (tested by HostileNirCliTest), and only the inputs it
// survives are read again in this process, where the sanitizers and the coverage see the reader
// and the lowering.
#include <fcntl.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/time.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>
#include <string_view>

#include <hdf5.h>

#include "compiler/frontend/nir_file.h"
#include "compiler/frontend/nir_lower.h"
#include "ir/error.h"

#if defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(undefined_behavior_sanitizer)
#define NEUROTILE_FUZZ_SANITIZED 1
#endif
#endif
#if defined(__SANITIZE_ADDRESS__)
#define NEUROTILE_FUZZ_SANITIZED 1
#endif
#ifdef NEUROTILE_FUZZ_SANITIZED
#include <sanitizer/common_interface_defs.h>
#endif
// clang's sanitizer runtime has the allocation hooks (the fuzz build); g++'s headers do not
// declare them (the sanitized replay build, which forks no child).
#if defined(NEUROTILE_FUZZ_SANITIZED) && __has_include(<sanitizer/allocator_interface.h>)
#include <sanitizer/allocator_interface.h>
#define NEUROTILE_FUZZ_MALLOC_HOOKS 1
#endif

namespace {

// A reader still reading one input after this much CPU time is HDF5 looping: the corpus's
// largest file is read in both processes and lowered in 5.4 ms (docs/reliability.md). HDF5 loops
// on many mutants of a file with a damaged global heap, so this limit weighs on the target's
// speed. The wall-clock alarm is a backstop for a reader that sleeps or waits.
constexpr suseconds_t kChildCpuMicroseconds = 50000;
constexpr unsigned kChildSeconds = 5;

frontend::nir::File read_image(std::string_view bytes) {
  return frontend::nir::read_nir_image(bytes, "input.nir");
}

// libFuzzer's -malloc_limit_mb (default -rss_limit_mb, default 2048): one allocation above it is
// a finding in the fuzzer. A child forked by the zygote (below) can run without libFuzzer's
// malloc hook (in a plain run the zygote starts before libFuzzer installs it), so the child checks
// the limit itself: an allocation that large inside HDF5 ends the child, as the hook would.
size_t malloc_limit_bytes = size_t{2048} << 20;

#ifdef NEUROTILE_FUZZ_MALLOC_HOOKS
void end_on_large_malloc(const volatile void*, size_t size) {
  if (size > malloc_limit_bytes) _exit(3);
}
#endif

// Makes this forked process a reader of untrusted files: its death is no finding (no artifact,
// no report), its output goes nowhere, and its time limits are its own, not libFuzzer's handlers.
void become_reader() {
#ifdef NEUROTILE_FUZZ_SANITIZED
  __sanitizer_set_death_callback(nullptr);
#endif
#ifdef NEUROTILE_FUZZ_MALLOC_HOOKS
  __sanitizer_install_malloc_and_free_hooks(end_on_large_malloc, nullptr);
#endif
  const int null = open("/dev/null", O_WRONLY);
  if (null >= 0) {
    dup2(null, STDOUT_FILENO);
    dup2(null, STDERR_FILENO);
  }
  signal(SIGALRM, SIG_DFL);
  signal(SIGPROF, SIG_DFL);
}

// Reads `bytes` under the limits: a read past them ends this process with SIGPROF or SIGALRM.
// Returns when the reader accepted the file or refused it with ir::Error.
void read_within_limits(std::string_view bytes) {
  const itimerval cpu{{0, 0}, {0, kChildCpuMicroseconds}};
  const itimerval off{{0, 0}, {0, 0}};
  setitimer(ITIMER_PROF, &cpu, nullptr);
  alarm(kChildSeconds);
  try {
    (void)read_image(bytes);
  } catch (const ir::Error&) {
  }
  alarm(0);
  setitimer(ITIMER_PROF, &off, nullptr);
}

// Reads `bytes` in this (forked) child and ends it: status 0 when the reader accepted or refused
// the file, a signal or another status when HDF5 crashed, looped or allocated past the limit.
[[noreturn]] void read_and_exit(std::string_view bytes) {
  become_reader();
  read_within_limits(bytes);
  _exit(0);
}

// Whether a child forked from this process reads `bytes` and ends normally.
bool survives_in_child(std::string_view bytes) {
  const pid_t child = fork();
  if (child < 0) return true;  // no child: read in this process only
  if (child == 0) read_and_exit(bytes);
  int status = 0;
  while (waitpid(child, &status, 0) < 0 && errno == EINTR) {
  }
  return WIFEXITED(status) && WEXITSTATUS(status) == 0;
}

// libFuzzer's own timers (SIGALRM for -timeout, and others) interrupt a blocking call without
// SA_RESTART: EINTR is no end of the peer, only a retry. (Taking it for one made the fuzzer fork
// every child itself from then on, at several times the cost.)
bool write_all(int fd, const void* data, size_t size) {
  const char* p = static_cast<const char*>(data);
  while (size > 0) {
    const ssize_t n = send(fd, p, size, MSG_NOSIGNAL);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return false;
    p += n;
    size -= static_cast<size_t>(n);
  }
  return true;
}

bool read_all(int fd, void* data, size_t size) {
  char* p = static_cast<char*>(data);
  while (size > 0) {
    const ssize_t n = ::read(fd, p, size);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return false;
    p += n;
    size -= static_cast<size_t>(n);
  }
  return true;
}

// One request on a socket: the input's length (uint64) and bytes.
bool send_input(int fd, std::string_view bytes) {
  const uint64_t size = bytes.size();
  return write_all(fd, &size, sizeof size) && write_all(fd, bytes.data(), size);
}

bool receive_input(int fd, std::string& input) {
  uint64_t size = 0;
  if (!read_all(fd, &size, sizeof size)) return false;
  input.resize(size);
  return size == 0 || read_all(fd, input.data(), size);
}

// A fresh child for every input spends most of its time on the memory it touches first (page
// faults of the allocator, HDF5's metadata cache of every file it opens) and on being forked. A
// reader that lives for a few inputs is faster: it reads input after input, each under the same
// limits, and answers one byte per input once the read returned. When HDF5 crashes, loops or
// allocates past the limit, the reader dies and the input counts as not survived; a new reader is
// forked for the next. A reader is retired after reads_per_reader() inputs. A long-lived one maps
// more and more memory and its HDF5 keeps more of what earlier files left, so a wild read inside
// HDF5 can find something to read where the fuzzer's own process would crash (docs/reliability.md:
// such an input crashes the fuzzer's process inside libhdf5 and is HDF5's, not neurotile's). So
// the default is a fresh reader for every input (36 executions a second), as faithful as a child
// can be, for runs that stop at the first crash (CI); a long run that records crashes and goes on
// sets NEUROTILE_NIR_FUZZ_READS_PER_READER (100 in the recorded run: readers of 10, 50 and 1 000
// inputs ran at 101, 115 and 125 executions a second).
int reads_per_reader() {
  static const int n = [] {
    const char* v = std::getenv("NEUROTILE_NIR_FUZZ_READS_PER_READER");
    const long parsed = v ? std::atol(v) : 1;
    return parsed >= 1 && parsed <= 1000000 ? static_cast<int>(parsed) : 1;
  }();
  return n;
}

[[noreturn]] void serve_reads(int fd) {
  become_reader();
  std::string input;
  while (receive_input(fd, input)) {
    read_within_limits(input);
    const char done = 1;
    if (!write_all(fd, &done, 1)) break;
  }
  _exit(0);
}

class Reader {
 public:
  // Whether the reader read `bytes` and lived. `keep_closed` is a descriptor the reader must not
  // hold (the zygote's end of the fuzzer's socket).
  bool survives(std::string_view bytes, int keep_closed) {
    if (fd_ >= 0 && served_ >= reads_per_reader()) retire();
    if (fd_ < 0 && !start(keep_closed)) return survives_in_child(bytes);
    char done = 0;
    if (send_input(fd_, bytes) && read_all(fd_, &done, 1)) {
      ++served_;
      return true;
    }
    retire();  // it died on this input
    return false;
  }

 private:
  bool start(int keep_closed) {
    int fds[2];
    if (socketpair(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0, fds) != 0) return false;
    const pid_t pid = fork();
    if (pid < 0) {
      close(fds[0]);
      close(fds[1]);
      return false;
    }
    if (pid == 0) {
      close(keep_closed);
      close(fds[0]);
      serve_reads(fds[1]);
    }
    close(fds[1]);
    pid_ = pid;
    fd_ = fds[0];
    served_ = 0;
    return true;
  }

  void retire() {
    close(fd_);  // a living reader sees the end of its input and exits
    int status = 0;
    while (waitpid(pid_, &status, 0) < 0 && errno == EINTR) {
    }
    fd_ = -1;
    pid_ = -1;
  }

  pid_t pid_ = -1;
  int fd_ = -1;
  int served_ = 0;
};

// Forking the fuzzer costs more than reading an input: copying the page tables of a process that
// holds the corpus and the sanitizers' shadow memory. So a small process, forked once before
// libFuzzer loads anything (the zygote), forks the readers instead. It serves requests on a
// socket: an input (send_input) in, one byte out (1: the reader survived it). It ends when the
// fuzzer closes the socket. Without it the fuzzer forks a child per input itself.
int zygote_socket = -1;

[[noreturn]] void serve(int fd) {
#ifdef NEUROTILE_FUZZ_SANITIZED
  __sanitizer_set_death_callback(nullptr);
#endif
  // Every reader would otherwise initialise the HDF5 library anew (its first call does).
  // Initialised here, once, each reader inherits it.
  (void)H5open();
  Reader reader;
  std::string input;
  while (receive_input(fd, input)) {
    const char answer = reader.survives(input, fd) ? 1 : 0;
    if (!write_all(fd, &answer, 1)) break;
  }
  _exit(0);
}

void start_zygote() {
  int fds[2];
  if (socketpair(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0, fds) != 0) return;
  const pid_t zygote = fork();
  if (zygote < 0) {
    close(fds[0]);
    close(fds[1]);
    return;
  }
  if (zygote == 0) {
    close(fds[0]);
    serve(fds[1]);
  }
  close(fds[1]);
  zygote_socket = fds[0];
}

// Whether a reader reads `bytes` and lives (accepted or refused with ir::Error).
bool hdf5_survives(std::string_view bytes) {
  if (zygote_socket >= 0) {
    char answer = 0;
    if (send_input(zygote_socket, bytes) && read_all(zygote_socket, &answer, 1)) return answer == 1;
    close(zygote_socket);  // the zygote is gone: fork from here from now on
    zygote_socket = -1;
  }
  return survives_in_child(bytes);
}

}  // namespace

// HDF5 keeps the objects it could not close after a damaged file until the library closes at
// exit, where it reports "infinite loop closing library" and LeakSanitizer sees them: those
// allocations are the library's. Allocations of neurotile's own code stay findings.
extern "C" const char* __lsan_default_suppressions() { return "leak:libhdf5\n"; }

extern "C" int LLVMFuzzerInitialize(int* argc, char*** argv) {
  long rss_mb = 2048;
  long malloc_mb = 0;
  for (int i = 1; i < *argc; ++i) {
    const std::string_view arg((*argv)[i]);
    if (arg.starts_with("-rss_limit_mb=")) rss_mb = std::atol(arg.data() + 14);
    if (arg.starts_with("-malloc_limit_mb=")) malloc_mb = std::atol(arg.data() + 17);
  }
  const long limit_mb = malloc_mb > 0 ? malloc_mb : rss_mb;
  if (limit_mb > 0) malloc_limit_bytes = static_cast<size_t>(limit_mb) << 20;
  start_zygote();
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string_view bytes(reinterpret_cast<const char*>(data), size);
  if (!hdf5_survives(bytes)) return 0;
  frontend::nir::File file;
  try {
    file = read_image(bytes);
  } catch (const ir::Error&) {
    return 0;
  }
  try {
    frontend::NirLowerOptions options;
    options.dt = 1e-3;
    options.timesteps = 2;
    frontend::lower_nir(file, options);
  } catch (const ir::Error&) {
  }
  return 0;
}
