"""Fleet keys and MAVLink 2 signing.

A fleet key is 32 random bytes stored as 64 hex digits in a file of mode 0600. With a
key set, the ground signs every frame it sends and the vehicles reject unsigned or
wrongly signed frames, and replays (the MAVLink 2 signing timestamps).
"""

from __future__ import annotations

import os
import secrets
import stat
import time
from pathlib import Path

from gcs.errors import InputError

# MAVLink signing timestamps count 10 us since 2015-01-01 00:00:00 UTC
_EPOCH_2015 = 1420070400


def new_key(path: "str | os.PathLike", overwrite: bool = False) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    flags = os.O_WRONLY | os.O_CREAT | (os.O_TRUNC if overwrite else os.O_EXCL)
    try:
        fd = os.open(path, flags, 0o600)
    except FileExistsError:
        raise InputError(f"{path}: exists (use --force to replace it)") from None
    with os.fdopen(fd, "w") as f:
        f.write(secrets.token_hex(32) + "\n")
    os.chmod(path, 0o600)
    return path


def read_key(path: "str | os.PathLike") -> bytes:
    path = Path(path)
    try:
        text = path.read_text().strip()
    except OSError as exc:
        raise InputError(f"{path}: cannot read the key ({exc.strerror})") from None
    try:
        key = bytes.fromhex(text)
    except ValueError:
        key = b""
    if len(key) != 32:
        raise InputError(f"{path}: a key is 64 hex digits")
    mode = stat.S_IMODE(path.stat().st_mode)
    if mode & 0o077:
        raise InputError(f"{path}: key readable by others (mode {mode:o}); chmod 600 it")
    return key


def signing_timestamp() -> int:
    return int((time.time() - _EPOCH_2015) * 1e5)


def setup(mav, key: bytes, link_id: int = 0, accept_unsigned: bool = False) -> None:
    """Sign outgoing frames of a pymavlink MAVLink object and check incoming ones."""
    mav.signing.secret_key = key
    mav.signing.link_id = link_id
    mav.signing.timestamp = signing_timestamp()
    mav.signing.sign_outgoing = True
    mav.signing.allow_unsigned_callback = (lambda m, msgid: True) if accept_unsigned else (lambda m, msgid: False)
