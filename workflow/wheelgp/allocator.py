"""Keep freed memory in the process: GP math allocates many n x n temporaries.

Every likelihood evaluation of an exact GP builds kernel matrices and their
gradients as fresh n x n arrays (2.9 MB each at n = 600), and glibc's malloc
hands blocks of that size back to the operating system when they are freed
(its dynamic mmap threshold starts at 128 KiB, its trim threshold at twice
that). Getting them back costs a page fault per 4 KiB page, zeroed by the
kernel: on the 2-core machines this project is measured on, a Matern-5/2
kernel matrix of 600 rows took 12 ms to compute, 3 ms of it arithmetic, and
the default study's largest evaluation job spent half its time there
(measured in ``docs/architecture.md``).

:func:`keep_freed_memory` raises both thresholds with ``mallopt``, so freed
blocks up to ``mmap_threshold`` are reused instead of returned; the price is
a resident size that stays at its peak. ``import wheelgp`` calls it once;
``WHEELGP_KEEP_FREED_MEMORY=0`` in the environment switches it off. It does
nothing outside glibc (macOS, musl), where the allocators behave differently.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import os
import sys

#: glibc's ``mallopt`` parameter numbers (malloc.h)
M_TRIM_THRESHOLD = -1
M_MMAP_THRESHOLD = -3
#: glibc's largest mmap threshold on 64-bit systems (DEFAULT_MMAP_THRESHOLD_MAX)
MAX_MMAP_THRESHOLD = 32 * 1024 * 1024

_state = {"applied": None}


def keep_freed_memory(
    mmap_threshold: int = MAX_MMAP_THRESHOLD, trim_threshold: int = 512 * 1024 * 1024
) -> bool:
    """Raise glibc's mmap and trim thresholds; True when both took effect.

    ``mmap_threshold``: blocks up to this size come from (and return to) the
    heap; ``trim_threshold``: free memory at the top of the heap kept before
    any is given back. Both in bytes. False (and nothing changed) where the
    environment switches it off or the C library has no ``mallopt``.
    """
    if os.environ.get("WHEELGP_KEEP_FREED_MEMORY", "1") == "0":
        return False
    if not sys.platform.startswith("linux"):
        return False
    try:
        libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6")
        mallopt = libc.mallopt
    except (OSError, AttributeError):
        return False
    mallopt.argtypes = (ctypes.c_int, ctypes.c_int)
    mallopt.restype = ctypes.c_int
    ok = bool(mallopt(M_MMAP_THRESHOLD, int(mmap_threshold)))
    ok = bool(mallopt(M_TRIM_THRESHOLD, int(trim_threshold))) and ok
    _state["applied"] = ok
    return ok


def applied() -> bool | None:
    """Whether :func:`keep_freed_memory` took effect in this process (None: not called)."""
    return _state["applied"]
