"""`gcs keys new [PATH]`: a fleet key for MAVLink 2 signing."""

from __future__ import annotations

import os
from pathlib import Path

DEFAULT = Path(os.environ.get("XDG_CONFIG_HOME", Path.home() / ".config")) / "gcs" / "fleet.key"


def run_new(args) -> int:
    from gcs.cli import print_json
    from gcs.link.signing import new_key

    path = new_key(args.path, overwrite=args.force)
    if args.json:
        print_json({"path": str(path), "mode": "0600"})
    else:
        print(path)
    return 0


def register(sub) -> None:
    p = sub.add_parser("keys", help="fleet keys for MAVLink 2 signing",
                       description="Fleet keys for MAVLink 2 signing: with a key, the ground signs "
                       "every frame and the vehicles reject unsigned, wrongly signed and replayed ones.",
                       epilog="example: gcs keys new ~/.config/gcs/fleet.key && gcs fly traj.csv --key-file ~/.config/gcs/fleet.key")
    ks = p.add_subparsers(dest="keys_command", metavar="ACTION")
    n = ks.add_parser("new", help="write a new random key (mode 0600)",
                      description="Write 32 random bytes as 64 hex digits to PATH, mode 0600.",
                      epilog="example: gcs keys new fleet.key")
    n.add_argument("path", nargs="?", default=str(DEFAULT), help=f"key file (default {DEFAULT})")
    n.add_argument("--force", action="store_true", help="replace an existing key")
    n.add_argument("--json", action="store_true", help="print one JSON document")
    n.set_defaults(func=run_new)
    p.set_defaults(func=lambda a: (p.print_help(), 2)[1])
