import json
import subprocess
import sys

import gcs


def _gcs(*args):
    return subprocess.run([sys.executable, "-m", "gcs.cli", *args], capture_output=True, text=True, timeout=120)


def test_version_and_help():
    r = _gcs("--version")
    assert r.returncode == 0 and r.stdout.strip() == f"gcs {gcs.__version__}"
    r = _gcs("--help")
    assert r.returncode == 0 and "flatness" in r.stdout and "bench" in r.stdout
    assert "not implemented" not in r.stdout.lower()


def test_every_subcommand_has_help_with_an_example():
    from gcs.cli import build_parser

    parser = build_parser()
    sub = next(a for a in parser._actions if a.__class__.__name__ == "_SubParsersAction")
    for name, p in sub.choices.items():
        assert p.description, name
        assert "example:" in (p.epilog or ""), name


def test_bench_flatness_json():
    r = _gcs("bench", "flatness", "--json", "--repeats", "3", "--samples", "2000")
    assert r.returncode == 0, r.stderr
    doc = json.loads(r.stdout)
    assert doc["samples"] == 2000 and doc["median_ms"] > 0 and doc["machine"]["cores"] >= 1
