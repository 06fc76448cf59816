"""Benchmarks behind `gcs bench NAME`, one module each.

A benchmark module defines `NAME`, `HELP`, optionally `add_arguments(parser)`, and
`run(args) -> dict`. The dict is printed as JSON (`--json`) or as indented lines, and
always carries the machine it was measured on (added by the command).
"""
