"""float32 matrix products on the reference BLAS (Debian's libblas3), whatever BLAS torch uses.

msign (neurons.py) runs in float32 and neurotile's interpreter computes it with sums in order and
no fused multiply-adds; the float64 cross-checks compare the two to 1e-9 relative, which holds
only while the twin's float32 products round alike. The reference BLAS sums in order; OpenBLAS
(tools/setup.sh) blocks long sums and, on most CPUs, uses FMA: on libero its msign(H1) differs by
2e-7 and spikes flip downstream (2026-12-20). So msign's products call the reference library's
sgemm through ctypes, loaded beside whatever torch loaded (RTLD_DEEPBIND: its own symbols first).
"""
import ctypes
import os

import numpy as np
import torch

REFERENCE_BLAS = "/usr/lib/x86_64-linux-gnu/blas/libblas.so.3"


def _load():
    try:
        return ctypes.CDLL(REFERENCE_BLAS, mode=os.RTLD_LOCAL | os.RTLD_DEEPBIND).sgemm_
    except (OSError, AttributeError):
        return None


_SGEMM = _load()


def available():
    """Whether the reference BLAS is installed (Debian package libblas3)."""
    return _SGEMM is not None


def _product(a, b):
    """a [m, k] @ b [k, n], C-contiguous float32 numpy arrays: column-major sgemm of b^T a^T."""
    m, k = a.shape
    n = b.shape[1]
    c = np.empty((m, n), dtype=np.float32)
    ref = ctypes.byref
    no_transpose = ctypes.c_char(b"N")
    _SGEMM(ref(no_transpose), ref(no_transpose), ref(ctypes.c_int(n)), ref(ctypes.c_int(m)),
           ref(ctypes.c_int(k)), ref(ctypes.c_float(1.0)), b.ctypes.data_as(ctypes.c_void_p),
           ref(ctypes.c_int(n)), a.ctypes.data_as(ctypes.c_void_p), ref(ctypes.c_int(k)),
           ref(ctypes.c_float(0.0)), c.ctypes.data_as(ctypes.c_void_p), ref(ctypes.c_int(n)))
    return c


def matmul(a, b):
    """a [B, m, k] @ b [B, k, n] (float32 tensors without gradient) on the reference BLAS."""
    if not available():
        raise RuntimeError(f"the reference BLAS {REFERENCE_BLAS} is not installed "
                           "(Debian package libblas3, tools/setup.sh)")
    x = np.ascontiguousarray(a.detach().numpy(), dtype=np.float32)
    y = np.ascontiguousarray(b.detach().numpy(), dtype=np.float32)
    out = np.stack([_product(x[i], y[i]) for i in range(x.shape[0])])
    return torch.from_numpy(out)
