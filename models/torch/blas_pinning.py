"""Pins the BLAS under torch before torch loads it, so the twin computes the same numbers run after
run, whatever the core count and whichever BLAS Debian selects (tools/setup.sh installs OpenBLAS).

OpenBLAS picks its kernels by CPU at run time and splits products over threads; both change the
rounding of float32 products. msign (neurons.py) runs in float32, and the float64 cross-checks
compare the twin with neurotile's interpreter to 1e-9 relative: on the tiny model that holds with
the reference BLAS and with OpenBLAS's kernels without fused multiply-adds (both 1.4e-15 at seed
1), not with its FMA kernels (9.2e-7 on sie.z_text, 2026-12-20), and a product's bytes change
with the thread count. So: one thread, and a kernel without FMA (Sandybridge's AVX kernels where
the CPU has AVX, else Nehalem's SSE ones). Variables already set are left alone; the reference
BLAS ignores them.

Import this module before numpy and torch: the BLAS reads the variables when it loads.
"""
import os


def _has_avx():
    try:
        with open("/proc/cpuinfo", encoding="ascii", errors="replace") as f:
            for line in f:
                if line.startswith("flags"):
                    return " avx " in f" {line.split(':', 1)[-1].strip()} "
    except OSError:
        pass
    return False


os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_CORETYPE", "Sandybridge" if _has_avx() else "Nehalem")
