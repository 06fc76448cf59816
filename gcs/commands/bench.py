"""`gcs bench NAME`: run a benchmark and print its figures.

Benchmark modules (gcs/bench/) are imported only when they run: their NAME and HELP
are read from the source, so `gcs --help` does not pay for numba or scipy."""

from __future__ import annotations

import argparse
import ast
import importlib
import json
import os
import platform
from pathlib import Path

from gcs.cli import print_json

BENCH_DIR = Path(__file__).resolve().parents[1] / "bench"


def _catalogue() -> dict[str, tuple[str, str]]:
    """NAME -> (module name, HELP), from the module sources."""
    found = {}
    for path in sorted(BENCH_DIR.glob("*.py")):
        if path.name.startswith("_"):
            continue
        consts = {}
        for node in ast.parse(path.read_text()).body:
            if isinstance(node, ast.Assign) and len(node.targets) == 1 and isinstance(node.targets[0], ast.Name):
                if node.targets[0].id in ("NAME", "HELP") and isinstance(node.value, ast.Constant):
                    consts[node.targets[0].id] = node.value.value
        if "NAME" in consts:
            found[consts["NAME"]] = (path.stem, consts.get("HELP", ""))
    return dict(sorted(found.items()))


def machine() -> dict:
    """Where a figure came from: quoted beside every benchmark result."""
    cpu = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    return {"cpu": cpu, "cores": os.cpu_count(), "python": platform.python_version()}


def register(sub) -> None:
    catalogue = _catalogue()
    listing = "; ".join(f"{name}: {help_}" for name, (_, help_) in catalogue.items())
    p = sub.add_parser(
        "bench",
        help="run a benchmark",
        description=f"Run a benchmark and print its figures with the machine they came from. "
        f"Benchmarks: {listing}; all: every benchmark with its defaults. "
        f"`gcs bench NAME --help` shows a benchmark's options.",
        epilog="example: gcs bench flatness --json",
    )
    p.add_argument("name", choices=[*catalogue, "all"], metavar="NAME", help="benchmark name, or all")
    p.add_argument("options", nargs=argparse.REMAINDER, help="the benchmark's options (e.g. --json)")
    p.set_defaults(func=lambda args: _run(catalogue, args))


def _parser(name: str, module) -> argparse.ArgumentParser:
    q = argparse.ArgumentParser(prog=f"gcs bench {name}", description=module.HELP)
    q.add_argument("--json", action="store_true", help="print one JSON document")
    if hasattr(module, "add_arguments"):
        module.add_arguments(q)
    return q


def _result(module, args) -> dict:
    result = module.run(args)
    result.setdefault("benchmark", module.NAME)
    result["machine"] = machine()
    return result


def _emit(result: dict, as_json: bool) -> None:
    if as_json:
        print_json(result)
    else:
        print(json.dumps(result, indent=2))


def _run(catalogue, args) -> int:
    names = list(catalogue) if args.name == "all" else [args.name]
    for name in names:
        module = importlib.import_module(f"gcs.bench.{catalogue[name][0]}")
        q = _parser(name, module)
        opts = q.parse_args(args.options if args.name != "all" else [o for o in args.options if o == "--json"])
        _emit(_result(module, opts), opts.json)
    return 0
