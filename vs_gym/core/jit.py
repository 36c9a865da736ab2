"""How the core's kernels are compiled: numba's ``njit`` with an on-disk cache (the one import of numba).

``cache=True`` stores the machine code beside the module (``__pycache__/*.nbi``, ``*.nbc``) or, where that folder is
not writable, under ``NUMBA_CACHE_DIR`` (docs/benchmarks.md, 'Compilation'). ``error_model="numpy"``: a division
by zero gives inf or nan, as in numpy, instead of raising. No ``fastmath``: operations are not reordered, so a
kernel's arithmetic is that of its formula, row by row, whatever the thread count.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, TypeVar

import numba

F = TypeVar("F", bound=Callable[..., Any])


def kernel(fn: F) -> F:
    """Compile ``fn`` (a function of arrays and scalars) as a cached, nopython kernel."""
    return numba.njit(cache=True, nogil=True, error_model="numpy")(fn)  # type: ignore[return-value]


def row(fn: F) -> F:
    """:func:`kernel` for a row function, inlined into the kernels that call it (numba IR inlining: a call per row
    would cost more than the row's arithmetic); still callable on its own."""
    return numba.njit(cache=True, nogil=True, error_model="numpy", inline="always")(fn)  # type: ignore[return-value]
