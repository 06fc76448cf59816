"""Flight logs in the MAVLink .tlog convention: every frame, in both directions,
prefixed by its reception (or sending) time as a big-endian uint64 of microseconds
since the Unix epoch (the ground's wall clock)."""

from __future__ import annotations

import struct
import threading
import time
from pathlib import Path

from gcs.link import dialect
from gcs.link.bridge import split_frames


class TlogWriter:
    def __init__(self, path):
        self.path = Path(path)
        self.f = open(self.path, "wb")
        self.lock = threading.Lock()
        self.frames = 0

    def write(self, frame: bytes, t_us: int | None = None) -> None:
        if t_us is None:
            t_us = time.time_ns() // 1000
        with self.lock:
            if self.f.closed:
                return
            self.f.write(struct.pack(">Q", t_us))
            self.f.write(frame)
            self.frames += 1

    def close(self) -> None:
        with self.lock:
            self.f.close()


def read_tlog(path):
    """Yields (t_us, message) for every frame of a tlog that decodes."""
    data = Path(path).read_bytes()
    mav = dialect.new_mavlink()
    i, n = 0, len(data)
    while i + 9 <= n:
        (t_us,) = struct.unpack_from(">Q", data, i)
        i += 8
        stx = data[i]
        if stx == 0xFD:
            length = data[i + 1] + 12 + (13 if data[i + 2] & 1 else 0)
        elif stx == 0xFE:
            length = data[i + 1] + 8
        else:
            raise ValueError(f"{path}: byte {i}: not a MAVLink frame")
        frame = data[i:i + length]
        i += length
        try:
            msg = mav.decode(bytearray(frame))
        except Exception:
            continue
        yield t_us, msg


__all__ = ["TlogWriter", "read_tlog", "split_frames"]
