"""Writing a file so that nobody ever sees half of it: a temporary file in the same folder, then ``os.replace``."""

from __future__ import annotations

import os
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import Any


def atomic_write(path: str | Path, data: str | bytes | Callable[[Any], Any], binary_file: bool = True) -> Path:
    """Write ``path`` through a temporary file in the same folder and a rename: a reader (or a resume after a kill)
    never sees a partial file, and a failure leaves neither the file nor the temporary behind. ``data`` is the
    content (``str`` is written as UTF-8) or a writer: called with the open binary file, or with the temporary
    path when ``binary_file`` is false (for writers that open the file themselves). Creates the parent folder."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, name = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    tmp = Path(name)
    try:
        with os.fdopen(fd, "wb") as f:
            if isinstance(data, (str, bytes)):
                f.write(data.encode() if isinstance(data, str) else data)
            elif binary_file:
                data(f)
            if not callable(data) or binary_file:
                f.flush()
                os.fsync(f.fileno())
        if callable(data) and not binary_file:
            data(str(tmp))
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)
    return path
