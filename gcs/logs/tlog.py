"""Flight logs in the MAVLink .tlog convention (docs/ARCHITECTURE.md, "Flight log"): every frame, in both
directions, prefixed by a big-endian uint64 of microseconds since the Unix epoch.

- `TlogWriter` appends records to a file it creates itself: an existing log is never
  overwritten (the file is opened with exclusive creation); `new_log_path` picks a
  fresh name in a logs folder, one file per flight.
- `iter_records` splits a tlog into (time, frame) records by the MAVLink framing
  (v2: 0xFD, 10-byte header, payload, CRC, 13-byte signature when incompat flag 1 is
  set; v1: 0xFE, 6-byte header, payload, CRC), with errors naming the file and the
  byte offset. A record cut short at the end of the file (a recorder stopped
  mid-write) is reported, not raised.
- `decode` yields pymavlink messages, decoded with the project's dialect
  (gcs.link.dialect); frames whose CRC does not check are yielded with `msg=None` and
  counted.

gcs.link.tlog (the link's recorder) has its own small writer and reader; this module
adds exclusive creation (no log is ever overwritten), fresh per-flight names, framing
errors that name the byte, truncated-tail handling and decode statistics.
"""

from __future__ import annotations

import os
import struct
import threading
import time
from dataclasses import dataclass, field
from datetime import datetime, timezone
from pathlib import Path
from typing import Iterator

from gcs.errors import InputError

STX_V2 = 0xFD
STX_V1 = 0xFE
_TS = struct.Struct(">Q")


def frame_length(buf, i: int) -> int:
    """Length of the MAVLink frame starting at buf[i] (needs 3 bytes there)."""
    stx = buf[i]
    if stx == STX_V2:
        return 10 + buf[i + 1] + 2 + (13 if buf[i + 2] & 0x01 else 0)
    if stx == STX_V1:
        return 6 + buf[i + 1] + 2
    raise ValueError(f"0x{stx:02x} is not a MAVLink start byte")


@dataclass
class Record:
    t_us: int
    offset: int  # byte offset of the record (its timestamp) in the file
    frame: bytes


@dataclass
class Stats:
    records: int = 0
    decoded: int = 0
    bad_crc: int = 0
    unknown: int = 0
    truncated_at: int | None = None  # byte offset of a record cut short at the end
    first_us: int | None = None
    last_us: int | None = None
    by_type: dict = field(default_factory=dict)


def iter_records(path, stats: Stats | None = None) -> Iterator[Record]:
    """The records of a tlog, in file order."""
    try:
        data = Path(path).read_bytes()
    except OSError as exc:
        raise InputError(f"{path}: cannot read: {exc.strerror or exc}") from None
    if not data:
        raise InputError(f"{path}: empty file (no tlog records)")
    i, n = 0, len(data)
    while i < n:
        if i + 8 + 3 > n:
            if stats is not None:
                stats.truncated_at = i
            return
        (t_us,) = _TS.unpack_from(data, i)
        try:
            length = frame_length(data, i + 8)
        except ValueError as exc:
            raise InputError(f"{path}: byte {i + 8}: {exc} (record {stats.records + 1 if stats else '?'}; "
                             "a tlog is [uint64 big-endian microseconds][MAVLink frame] repeated)") from None
        if i + 8 + length > n:
            if stats is not None:
                stats.truncated_at = i
            return
        if stats is not None:
            stats.records += 1
            stats.first_us = t_us if stats.first_us is None else stats.first_us
            stats.last_us = t_us
        yield Record(t_us, i, bytes(data[i + 8: i + 8 + length]))
        i += 8 + length


def load_dialect():
    """The pymavlink module of the project's dialect (firmware/mavlink/gcs.xml), as
    gcs.link.dialect loads (and if need be generates) it."""
    from gcs.link import dialect

    return dialect.load()


def new_decoder(module=None):
    mod = module or load_dialect()
    mav = mod.MAVLink(None, srcSystem=255, srcComponent=190)
    return mav


def decode(path, module=None, stats: Stats | None = None) -> Iterator[tuple[Record, object]]:
    """(record, message) for every record; message None when the frame's CRC fails."""
    mod = module or load_dialect()
    mav = new_decoder(mod)
    st = stats if stats is not None else Stats()
    for rec in iter_records(path, st):
        try:
            msg = mav.decode(bytearray(rec.frame))
        except mod.MAVError:
            st.bad_crc += 1
            yield rec, None
            continue
        name = msg.get_type()
        if name == "UNKNOWN" or msg.__class__.__name__ == "MAVLink_unknown":
            st.unknown += 1
        else:
            st.decoded += 1
        st.by_type[name] = st.by_type.get(name, 0) + 1
        yield rec, msg


class TlogWriter:
    """Appends (timestamp, frame) records to a new file; thread-safe.

    The file is created with exclusive creation: an existing log is never overwritten
    (FileExistsError instead)."""

    def __init__(self, path, _reserved: bool = False):
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        if _reserved:  # an empty file new_log_path created for us
            self._f = open(self.path, "ab")
            if self._f.tell() != 0:
                self._f.close()
                raise FileExistsError(f"{self.path}: not empty")
        else:
            self._f = open(self.path, "xb")
        self._lock = threading.Lock()
        self.frames = 0

    def write(self, frame: bytes, t_us: int | None = None) -> None:
        if t_us is None:
            t_us = time.time_ns() // 1000
        with self._lock:
            if self._f.closed:
                return
            self._f.write(_TS.pack(int(t_us)) + bytes(frame))
            self.frames += 1

    def truncate(self) -> None:
        """Forgets every record written so far (a lock-step flight's log starts at
        simulated time 0: what came before depends on start-up order)."""
        with self._lock:
            if not self._f.closed:
                self._f.seek(0)
                self._f.truncate()
                self.frames = 0

    def flush(self) -> None:
        with self._lock:
            if not self._f.closed:
                self._f.flush()

    def close(self) -> None:
        with self._lock:
            if not self._f.closed:
                self._f.flush()
                os.fsync(self._f.fileno())
                self._f.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def new_log_path(folder, stem: str = "flight", now: datetime | None = None) -> Path:
    """A fresh .tlog path in `folder` named by the UTC time (``flight-20261213T113444Z.tlog``),
    with ``-2``, ``-3``... when that name is taken. The file is created empty here, so two
    flights starting in the same second still get two files."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    now = now or datetime.now(timezone.utc)
    base = f"{stem}-{now.strftime('%Y%m%dT%H%M%SZ')}"
    k = 1
    while True:
        p = folder / (f"{base}.tlog" if k == 1 else f"{base}-{k}.tlog")
        try:
            with open(p, "xb"):
                pass
            return p
        except FileExistsError:
            k += 1


def open_new_log(folder, stem: str = "flight") -> TlogWriter:
    """A writer on a fresh log in `folder` (one file per flight, never overwritten)."""
    return TlogWriter(new_log_path(folder, stem), _reserved=True)
