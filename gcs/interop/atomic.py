"""Atomic binary writes (the binary twin of gcs.trajectory.write_atomic): a temporary
file in the same folder, flushed and synced, then os.replace, so a reader sees the old
file or the new one, never half of one."""

from __future__ import annotations

import contextlib
import os
import tempfile
from pathlib import Path


def write_bytes_atomic(path, data: bytes) -> None:
    with open_atomic(path) as f:
        f.write(data)


@contextlib.contextmanager
def open_atomic(path):
    """A binary file object that becomes `path` only when the block ends without error."""
    path = Path(path)
    fd, tmp = tempfile.mkstemp(dir=path.parent or ".", prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as f:
            yield f
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
