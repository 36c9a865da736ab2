"""How the core's kernels are compiled: numba's ``njit`` with an on-disk cache (the one import of numba).

``cache=True`` stores the machine code beside the module (``__pycache__/*.nbi``, ``*.nbc``) or, where that folder is
not writable, under ``NUMBA_CACHE_DIR`` (docs/benchmarks.md, 'Compilation'). ``error_model="numpy"``: a division
by zero gives inf or nan, as in numpy, instead of raising. No ``fastmath``: operations are not reordered, so a
kernel's arithmetic is that of its formula, row by row, whatever the thread count.

numba keys a cached kernel on its own file only, not on the row functions it inlines from other modules, so an edit
of ``view.py`` alone would leave stale machine code in the cache of ``circle.py``: :func:`drop_stale_cache` keeps a
stamp of every core source file's contents beside the cache and empties the cache when the stamp differs.
"""

from __future__ import annotations

import hashlib
from collections.abc import Callable
from pathlib import Path
from typing import Any, TypeVar

import numba

F = TypeVar("F", bound=Callable[..., Any])
_CORE = Path(__file__).resolve().parent


def sources_stamp(folder: Path = _CORE) -> str:
    """A hash of the contents of every ``*.py`` of the core (what a cached kernel may have inlined)."""
    h = hashlib.sha256()
    for p in sorted(folder.glob("*.py")):
        h.update(p.name.encode() + b"\0" + p.read_bytes() + b"\0")
    return h.hexdigest()


def drop_stale_cache(folder: Path = _CORE) -> None:
    """Delete the kernels' cache files (``__pycache__/*.nbi``, ``*.nbc``) when the core's sources changed since the
    cache was written (stamp ``__pycache__/vs_gym_core.stamp``); a folder that is not writable is left alone."""
    cache = folder / "__pycache__"
    stamp_file, stamp = cache / "vs_gym_core.stamp", sources_stamp(folder)
    try:
        if stamp_file.is_file() and stamp_file.read_text() == stamp:
            return
        for f in [*cache.glob("*.nbi"), *cache.glob("*.nbc")]:
            f.unlink(missing_ok=True)
        cache.mkdir(exist_ok=True)
        stamp_file.write_text(stamp)
    except OSError:
        pass


drop_stale_cache()


def kernel(fn: F) -> F:
    """Compile ``fn`` (a function of arrays and scalars) as a cached, nopython kernel."""
    return numba.njit(cache=True, nogil=True, error_model="numpy")(fn)  # type: ignore[return-value]


def row(fn: F) -> F:
    """:func:`kernel` for a row function, inlined into the kernels that call it (numba IR inlining: a call per row
    would cost more than the row's arithmetic); still callable on its own."""
    return numba.njit(cache=True, nogil=True, error_model="numpy", inline="always")(fn)  # type: ignore[return-value]
