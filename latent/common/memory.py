"""Large arrays on huge pages, where the system gives them.

A planning update in a large maze reads a few entries at random addresses of tables of several MB
(Q, the model): with 4 KiB pages each such read also needs a page-table entry that is rarely in the
TLB, and every page is a fault on first touch. Linux backs memory with 2 MiB pages
(transparent huge pages) where a program asks with ``madvise(MADV_HUGEPAGE)`` (the ``madvise`` mode,
a common default; with ``always`` it does so anyway, with ``never`` not at all), and numpy asks for
every allocation of at least 4 MiB. :func:`zeros` therefore allocates an array of more than
256 KiB inside a zeroed numpy buffer of at least 4 MiB + 2 MiB, starting at a 2 MiB boundary (so
its 32-byte Q rows never straddle two cache lines either). Only what is touched takes memory: a
1 MiB array costs one 2 MiB page. The values are those of ``np.zeros``; only the addresses differ.
"""

from __future__ import annotations

import numpy as np

HUGE_PAGE = 2 << 20
NUMPY_HUGE = 4 << 20  # numpy's threshold for madvise(MADV_HUGEPAGE)
SMALL = 256 << 10  # below this an array stays an ordinary np.zeros


def zeros(shape, dtype) -> np.ndarray:
    """``np.zeros(shape, dtype)``, on huge pages when it is larger than 256 KiB (module docstring)."""
    dtype = np.dtype(dtype)
    n_bytes = int(np.prod(shape)) * dtype.itemsize
    if n_bytes <= SMALL:
        return np.zeros(shape, dtype=dtype)
    buffer = np.zeros(max(n_bytes, NUMPY_HUGE) + HUGE_PAGE, dtype=np.uint8)
    start = -buffer.ctypes.data % HUGE_PAGE
    return buffer[start : start + n_bytes].view(dtype).reshape(shape)
