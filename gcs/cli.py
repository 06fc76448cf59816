"""The `gcs` command.

Each subcommand lives in its own module under `gcs/commands/` and exposes
`register(subparsers)`, which adds its parser and sets `func` to a callable taking the
parsed arguments and returning an exit status. Modules are discovered, so adding a
subcommand never edits this file.
"""

from __future__ import annotations

import argparse
import importlib
import json
import pkgutil
import sys

from gcs import __version__
from gcs.errors import InputError


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="gcs",
        description="Ground control station and mission planner for Crazyflie-class "
        "quadrotors: plan jobs around obstacles, preview what the vehicle must do, fly "
        "simulated vehicles.",
        epilog="Run `gcs COMMAND --help` for the options and an example of each command.",
    )
    parser.add_argument("--version", action="version", version=f"gcs {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    import gcs.commands as commands

    for info in sorted(pkgutil.iter_modules(commands.__path__), key=lambda m: m.name):
        module = importlib.import_module(f"gcs.commands.{info.name}")
        module.register(sub)
    return parser


def print_json(document) -> None:
    """Print one JSON document on stdout (the `--json` contract)."""
    json.dump(document, sys.stdout, separators=(",", ":"), allow_nan=False)
    sys.stdout.write("\n")


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    try:
        return int(args.func(args) or 0)
    except InputError as exc:
        print(f"gcs {args.command}: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        return 130


if __name__ == "__main__":
    sys.exit(main())
