// Fuzz target: the NIR reader (compiler/frontend/nir_file.h) on a file image in memory
// (read_nir_image), then the lowering of every file it accepts (lower_nir, docs/nir.md) with a
// step dt, so what the reader lets through reaches the lowering's checks and the IR verifier.
// The refusals of both are ir::Error.
//
// HDF5 (the distribution's library, not instrumented) crashes, loops or allocates without bound
// on some damaged files before the reader's checks can turn them away; neurotile reads files in a
// child process for that (compiler/frontend/nir_sandbox.h, fuzz/regressions/nir_hdf5/). So each
// input is first read by a forked child: an input the child does not survive is HDF5's and the
// child process's to answer (tested by HostileNirCliTest), and only the inputs it survives are
// read again in this process, where the sanitizers and the coverage see the reader and the
// lowering.
#include <fcntl.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/time.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>
#include <string_view>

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

// A child still reading after this much CPU time is HDF5 looping: the corpus's largest file is
// read in both processes and lowered in 5.4 ms (docs/reliability.md). HDF5 loops on many mutants
// of a file with a damaged global heap, so this limit weighs on the target's speed. The wall-clock alarm is a backstop for a child
// that sleeps or waits.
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

// Reads `bytes` in this (forked) child with its limits and ends it: status 0 when the reader
// accepted or refused the file with ir::Error, a signal when HDF5 crashed or looped.
[[noreturn]] void read_and_exit(std::string_view bytes) {
  // The child is not the fuzzer: its death is no finding (no artifact, no report), and its
  // time limits are its own, not libFuzzer's handlers of them.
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
  const itimerval cpu{{0, 0}, {0, kChildCpuMicroseconds}};
  setitimer(ITIMER_PROF, &cpu, nullptr);
  alarm(kChildSeconds);
  try {
    (void)read_image(bytes);
  } catch (const ir::Error&) {
  }
  _exit(0);
}

// Whether a child forked from this process reads `bytes` and ends normally.
bool survives_in_child(std::string_view bytes) {
  const pid_t child = fork();
  if (child < 0) return true;  // no child: read in this process only
  if (child == 0) read_and_exit(bytes);
  int status = 0;
  while (waitpid(child, &status, 0) < 0) {
  }
  return WIFEXITED(status) && WEXITSTATUS(status) == 0;
}

bool write_all(int fd, const void* data, size_t size) {
  const char* p = static_cast<const char*>(data);
  while (size > 0) {
    const ssize_t n = send(fd, p, size, MSG_NOSIGNAL);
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
    if (n <= 0) return false;
    p += n;
    size -= static_cast<size_t>(n);
  }
  return true;
}

// Forking the fuzzer for every input costs more than reading it: copying the page tables of a
// process that holds the corpus and the sanitizers' shadow memory. So a small process, forked
// once before libFuzzer loads anything (the zygote), forks the children instead. It serves
// requests on a socket: the input's length (uint64) and bytes in, one byte out (1: the child
// survived). It ends when the fuzzer closes the socket. Without it the fuzzer forks directly.
int zygote_socket = -1;

[[noreturn]] void serve(int fd) {
#ifdef NEUROTILE_FUZZ_SANITIZED
  __sanitizer_set_death_callback(nullptr);
#endif
  std::string input;
  for (;;) {
    uint64_t size = 0;
    if (!read_all(fd, &size, sizeof size)) _exit(0);
    input.resize(size);
    if (size > 0 && !read_all(fd, input.data(), size)) _exit(0);
    const char answer = survives_in_child(input) ? 1 : 0;
    if (!write_all(fd, &answer, 1)) _exit(0);
  }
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

// Whether a child reads `bytes` and ends normally (accepted or refused with ir::Error).
bool hdf5_survives(std::string_view bytes) {
  if (zygote_socket >= 0) {
    const uint64_t size = bytes.size();
    char answer = 0;
    if (write_all(zygote_socket, &size, sizeof size) && write_all(zygote_socket, bytes.data(), size) &&
        read_all(zygote_socket, &answer, 1))
      return answer == 1;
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
