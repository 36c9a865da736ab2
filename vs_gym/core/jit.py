"""How the core's kernels are compiled: numba's ``njit`` with an on-disk cache (the one import of numba), and the
one intrinsic they need (:func:`next_double`, a draw from a numpy bit generator by address).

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
from llvmlite import ir
from numba import types
from numba.extending import intrinsic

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


#: the options of every compiled function of the core
_OPTIONS = {"cache": True, "nogil": True, "error_model": "numpy"}


def kernel(fn: F) -> F:
    """Compile ``fn`` (a loop over rows, of arrays and scalars, that allocates nothing) as a cached, nopython kernel
    without numba's reference counting (``_nrt=False``): every view a row takes of its arrays (``cTo[i]``) would
    otherwise cost an out-of-line increment and decrement of a shared counter, about four times a row's own
    arithmetic (docs/benchmarks.md, 'Cost of a kernel row'). A kernel that needs scratch arrays is an :func:`allocating`
    one that hands them to a kernel. A large function that several kernels call, rarely (the exact occlusion test of
    an outline, run only near obstacles), is a kernel too, called rather than inlined, so that it is compiled once
    (docs/benchmarks.md, 'Compilation')."""
    return numba.njit(_nrt=False, **_OPTIONS)(fn)  # type: ignore[return-value]


def allocating(fn: F) -> F:
    """:func:`kernel` for a function that allocates (its rows' scratch arrays, or its result), with reference
    counting; its loop over rows is a :func:`kernel` that it calls once."""
    return numba.njit(**_OPTIONS)(fn)  # type: ignore[return-value]


def row(fn: F) -> F:
    """:func:`kernel` for a row function, inlined into the kernels that call it (numba IR inlining: a call per row
    would cost more than the row's arithmetic); still callable on its own."""
    return numba.njit(inline="always", **_OPTIONS)(fn)  # type: ignore[return-value]


#: the fields of numpy's ``bitgen_t`` (``numpy/random/bitgen.h``): ``state``, ``next_uint64``, ``next_uint32``,
#: ``next_double``, ``next_raw``; a ``BitGenerator``'s ``ctypes.bit_generator`` is the address of its own
_BITGEN_NEXT_DOUBLE = 3


@intrinsic
def next_double(typingctx: Any, bitgen: Any) -> Any:
    """``bitgen->next_double(bitgen->state)`` for the ``bitgen_t`` at the address ``bitgen`` (an integer: a numpy
    ``BitGenerator``'s ``ctypes.bit_generator.value``, numpy's documented interface for compiled code): the double
    that ``Generator.random()`` would draw next, advancing the same state. The generator must outlive the call."""
    if not isinstance(bitgen, types.Integer):
        return None

    def codegen(context: Any, builder: Any, signature: Any, args: Any) -> Any:
        i8p = ir.IntType(8).as_pointer()
        fnty = ir.FunctionType(ir.DoubleType(), [i8p])
        struct = ir.LiteralStructType([i8p, i8p, i8p, fnty.as_pointer(), i8p])
        p = builder.inttoptr(args[0], struct.as_pointer())
        i32 = ir.IntType(32)
        state = builder.load(builder.gep(p, [ir.Constant(i32, 0), ir.Constant(i32, 0)]))
        fn = builder.load(builder.gep(p, [ir.Constant(i32, 0), ir.Constant(i32, _BITGEN_NEXT_DOUBLE)]))
        return builder.call(fn, [state])

    return types.float64(bitgen), codegen


def bitgen_address(rng: Any) -> int:
    """The address of ``rng``'s ``bitgen_t`` (``rng``: a ``np.random.Generator``), for :func:`next_double`."""
    return int(rng.bit_generator.ctypes.bit_generator.value)
