"""Result files of an evaluation: ``<label>.json`` and ``<label>.csv`` written atomically under the label's lock,
and the checks of an output folder."""

from __future__ import annotations

import contextlib
import csv
import io
import json
import math
import os
import socket
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np

try:
    import fcntl
except ImportError:  # not POSIX: the lock is the lock file's existence (O_EXCL), removed by hand after a crash
    fcntl = None  # type: ignore[assignment]

from agents.atomic import atomic_write
from agents.bench.metrics import EPISODE_FIELDS
from agents.bench.suites import check_name


def jsonable(x: Any) -> Any:
    if isinstance(x, float) and not math.isfinite(x):
        return None
    if isinstance(x, dict):
        return {k: jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [jsonable(v) for v in x]
    if isinstance(x, np.ndarray):
        return jsonable(x.tolist())
    if isinstance(x, np.generic):
        return jsonable(x.item())
    return x


def result_paths(out: Path, label: str) -> tuple[Path, Path]:
    """``out/<label>.json`` and ``out/<label>.csv``."""
    check_name(label, "result label")
    return Path(out) / f"{label}.json", Path(out) / f"{label}.csv"


def check_no_results(paths: list[Path], overwrite: bool) -> None:
    """FileExistsError naming the first existing file unless ``overwrite``."""
    if overwrite:
        return
    for p in paths:
        if Path(p).exists():
            raise FileExistsError(f"{p} exists; use --overwrite to replace it (or --out elsewhere)")


def _csv_cell(v: Any) -> Any:
    return json.dumps(jsonable(v)) if isinstance(v, (list, dict)) else v


class ResultLockedError(FileExistsError):
    """Another writer holds the lock of a result label (:func:`result_lock`)."""


#: lock files this process holds: absolute path -> open descriptor (a held lock is re-entered, not re-taken)
_HELD_LOCKS: dict[str, int] = {}


def lock_path(out: Path, label: str) -> Path:
    """The lock file of ``out/<label>.json`` and ``.csv``: ``out/.<label>.lock`` (never ``*.json``)."""
    check_name(label, "result label")
    return Path(out) / f".{label}.lock"


def _holder(fd: int) -> str:
    with contextlib.suppress(OSError):
        text = os.pread(fd, 200, 0).decode(errors="replace").strip()
        if text:
            return f" (held by {text})"
    return ""


def _take_lock(path: Path) -> int:
    """An open descriptor of ``path`` holding its exclusive lock; ResultLockedError at once if another holds it.
    With ``fcntl`` the lock is an ``flock`` (the kernel drops it when its holder dies, even by ``kill -9``; a lock
    file left behind then is free to take); the path must still name the locked file after locking, since a
    holder unlinks it on release."""
    for _ in range(20):
        if fcntl is None:
            try:
                fd = os.open(path, os.O_RDWR | os.O_CREAT | os.O_EXCL, 0o644)
            except FileExistsError:
                raise ResultLockedError(f"{path} exists: another writer is writing these results (remove the "
                                        "file if no vs-gym command is running)") from None
        else:
            fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except OSError:
                holder = _holder(fd)
                os.close(fd)
                raise ResultLockedError(f"another writer is writing these results: {path} is locked{holder}; wait "
                                        "for it, or use another --out") from None
            try:
                same = os.stat(path).st_ino == os.fstat(fd).st_ino
            except FileNotFoundError:
                same = False
            if not same:  # the holder released (and unlinked) it between our open and our lock: take it anew
                os.close(fd)
                continue
        os.ftruncate(fd, 0)
        os.write(fd, f"pid {os.getpid()} on {socket.gethostname()}\n".encode())
        return fd
    raise ResultLockedError(f"{path}: cannot take the lock (it keeps changing hands)")


@contextlib.contextmanager
def result_lock(out: str | Path, label: str) -> Iterator[Path]:
    """Hold the lock of ``out/<label>.json`` and ``.csv`` (:func:`lock_path`): a second writer, in another process,
    gets ResultLockedError at once, so two writers of one label cannot both succeed. Re-entrant in this process.
    Creates ``out`` if needed; on leaving, the lock file is removed, and on an error so are the folders it created
    when they are empty (a refused command leaves nothing behind)."""
    path = lock_path(Path(out), label)
    key = os.path.abspath(path)
    if key in _HELD_LOCKS:
        yield path
        return
    created = []
    for d in reversed([Path(out), *Path(out).parents]):
        if not d.exists():
            d.mkdir(exist_ok=True)
            created.append(d)
    try:
        fd = _take_lock(path)
    except BaseException:
        _remove_empty(created)
        raise
    _HELD_LOCKS[key] = fd
    ok = False
    try:
        yield path
        ok = True
    finally:
        del _HELD_LOCKS[key]
        try:
            path.unlink(missing_ok=True)
        finally:
            os.close(fd)
        if not ok:
            _remove_empty(created)


def _remove_empty(dirs: list[Path]) -> None:
    for d in reversed(dirs):
        with contextlib.suppress(OSError):
            d.rmdir()


def write_result(result: dict[str, Any], out: Path, label: str, overwrite: bool = True) -> tuple[Path, Path]:
    """``out/<label>.json`` (suite, policy, summary, episodes) and ``out/<label>.csv`` (one row per episode; pose
    matrices and ``policy_info`` as JSON), each written atomically, both under the label's lock
    (:func:`result_lock`; ResultLockedError when another writer holds it) and checked for existing files under
    it (``overwrite``): the two files always come from one writer."""
    jpath, cpath = result_paths(out, label)
    body = {k: v for k, v in result.items() if k != "trajectories"}
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=EPISODE_FIELDS, lineterminator="\n")
    w.writeheader()
    for e in result["episodes"]:
        w.writerow({k: _csv_cell(e.get(k)) for k in EPISODE_FIELDS})
    json_text = json.dumps(jsonable(body), indent=2)
    with result_lock(out, label):
        check_no_results([jpath, cpath], overwrite)
        atomic_write(jpath, json_text)
        atomic_write(cpath, buf.getvalue())
    return jpath, cpath


def prepare_out(out: Path, overwrite: bool) -> Path:
    """Check that ``out`` may be written: an existing non-empty directory (or a file) is an error unless
    ``overwrite``. Creates nothing: writers create the folder when they have something to write."""
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise FileExistsError(f"output path {out} exists and is not a directory")
    if out.exists() and any(out.iterdir()) and not overwrite:
        raise FileExistsError(f"output directory {out} exists and is not empty; use --overwrite")
    return out
