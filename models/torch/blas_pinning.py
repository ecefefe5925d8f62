"""Pins the BLAS under torch before torch loads it, so the twin computes the same numbers run after
run, whatever the core count and whichever BLAS Debian selects (tools/setup.sh installs OpenBLAS).

OpenBLAS picks its kernels by CPU at run time and splits products over threads, and both change
how a product rounds: a 1000 x 777 x 513 float32 product's bytes differ between one and two
threads (2026-12-20). So: one thread, and one kernel on every CPU with AVX (Sandybridge's; it
uses no fused multiply-adds), Nehalem's SSE kernel on the others. msign does not depend on this:
its products run on the reference BLAS (reference_blas.py). Variables already set are left
alone; the reference BLAS ignores them.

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
