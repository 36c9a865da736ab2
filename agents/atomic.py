"""Writing a file so that nobody ever sees half of it: a temporary file in the same folder, then ``os.replace``."""

from __future__ import annotations

import os
import secrets
from collections.abc import Callable
from pathlib import Path
from typing import Any

_BYTES = (bytes, bytearray, memoryview)


def atomic_write(path: str | Path, data: str | bytes | Callable[[Any], Any], binary_file: bool = True) -> Path:
    """Write ``path`` through a temporary file in the same folder and a rename: a reader (or a resume after a kill)
    never sees a partial file, and a failure leaves neither the file nor the temporary behind. ``data`` is the
    content (``str`` is written as UTF-8, or any bytes-like object) or a writer: called with the open binary file,
    or with the temporary path when ``binary_file`` is false (for writers that open the file themselves). The
    file is flushed to disk before the rename, gets the permissions a plain ``open`` gives (the umask's), and its
    folder is created if needed. Returns ``path``."""
    if not (isinstance(data, (str, *_BYTES)) or callable(data)):
        raise TypeError(f"atomic_write needs str, bytes or a writer, got {type(data).__name__}")
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.{secrets.token_hex(4)}.tmp")
    try:
        with open(tmp, "xb") as f:  # mode 0o666 & ~umask, as open() gives the file itself
            if isinstance(data, str):
                f.write(data.encode())
            elif isinstance(data, _BYTES):
                f.write(data)
            elif binary_file:
                data(f)
        if callable(data) and not binary_file:
            data(str(tmp))
        fd = os.open(tmp, os.O_RDONLY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)
    return path
