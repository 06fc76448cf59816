"""`gcs bench NAME`: run a benchmark and print its figures."""

from __future__ import annotations

import importlib
import json
import os
import pkgutil
import platform

from gcs.cli import print_json


def _benchmarks() -> dict:
    import gcs.bench as bench

    found = {}
    for info in pkgutil.iter_modules(bench.__path__):
        module = importlib.import_module(f"gcs.bench.{info.name}")
        found[module.NAME] = module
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
    benches = _benchmarks()
    p = sub.add_parser(
        "bench",
        help="run a benchmark",
        description="Run a benchmark and print its figures with the machine they came "
        "from. `all` runs every benchmark.",
        epilog="example: gcs bench flatness --json",
    )
    names = sub_names = p.add_subparsers(dest="bench", metavar="NAME")
    for name, module in benches.items():
        q = sub_names.add_parser(name, help=module.HELP, description=module.HELP)
        q.add_argument("--json", action="store_true", help="print one JSON document")
        if hasattr(module, "add_arguments"):
            module.add_arguments(q)
        q.set_defaults(func=lambda args, m=module: _run_one(m, args))
    q = names.add_parser("all", help="run every benchmark with its defaults")
    q.add_argument("--json", action="store_true")
    q.set_defaults(func=lambda args: _run_all(benches, args))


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


def _run_one(module, args) -> int:
    _emit(_result(module, args), args.json)
    return 0


def _run_all(benches, args) -> int:
    for name, module in benches.items():
        q = _default_args(module)
        _emit(_result(module, q), args.json)
    return 0


def _default_args(module):
    import argparse

    p = argparse.ArgumentParser()
    if hasattr(module, "add_arguments"):
        module.add_arguments(p)
    ns = p.parse_args([])
    ns.json = True
    return ns
