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
#include <sys/wait.h>
#include <unistd.h>

#include <cstddef>
#include <cstdint>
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

namespace {

constexpr unsigned kChildSeconds = 5;  // a child still reading then is HDF5 looping

frontend::nir::File read(std::string_view bytes) {
  return frontend::nir::read_nir_image(bytes, "input.nir");
}

// Whether a forked child reads `bytes` and ends normally (accepted or refused with ir::Error).
bool hdf5_survives(std::string_view bytes) {
  const pid_t child = fork();
  if (child < 0) return true;  // no child: read in this process only
  if (child == 0) {
    // The child is not the fuzzer: its death is no finding (no artifact, no report), and its
    // time limit is its own alarm, not libFuzzer's handler of it.
#ifdef NEUROTILE_FUZZ_SANITIZED
    __sanitizer_set_death_callback(nullptr);
#endif
    const int null = open("/dev/null", O_WRONLY);
    if (null >= 0) {
      dup2(null, STDOUT_FILENO);
      dup2(null, STDERR_FILENO);
    }
    signal(SIGALRM, SIG_DFL);
    alarm(kChildSeconds);
    try {
      (void)read(bytes);
    } catch (const ir::Error&) {
    }
    _exit(0);
  }
  int status = 0;
  while (waitpid(child, &status, 0) < 0) {
  }
  return WIFEXITED(status) && WEXITSTATUS(status) == 0;
}

}  // namespace

// HDF5 keeps the objects it could not close after a damaged file until the library closes at
// exit, where it reports "infinite loop closing library" and LeakSanitizer sees them: those
// allocations are the library's. Allocations of neurotile's own code stay findings.
extern "C" const char* __lsan_default_suppressions() { return "leak:libhdf5\n"; }

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string_view bytes(reinterpret_cast<const char*>(data), size);
  if (!hdf5_survives(bytes)) return 0;
  frontend::nir::File file;
  try {
    file = read(bytes);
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
