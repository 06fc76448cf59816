"""Atomic file writes: a temporary file in the same folder, flushed and synced, then
os.replace, so a reader sees the old file or the new one, never half of one. Every
file the project writes for a user (missions, trajectories, exports) goes through here."""

from __future__ import annotations

import contextlib
import os
import tempfile
from pathlib import Path


@contextlib.contextmanager
def open_atomic(path, mode: str = "wb", encoding: str | None = None):
    """A file object that becomes `path` only when the block ends without error."""
    path = Path(path)
    fd, tmp = tempfile.mkstemp(dir=path.parent or ".", prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, mode, encoding=encoding) as f:
            yield f
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def write_bytes_atomic(path, data: bytes) -> None:
    with open_atomic(path, "wb") as f:
        f.write(data)


def write_text_atomic(path, text: str) -> None:
    with open_atomic(path, "w", encoding="utf-8") as f:
        f.write(text)
