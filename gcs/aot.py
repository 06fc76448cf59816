"""`python -m gcs.aot`: build the ahead-of-time kernel extensions (see gcs.kernels)
into the package directory. Run by `make setup`; takes about a minute."""

from __future__ import annotations

import importlib
import sys
from pathlib import Path

from gcs.kernels import GROUPS, cpu_key, module_name, source_hash


def build(group: str, out_dir: Path) -> Path:
    from numba.pycc import CC

    mod_name, exports = GROUPS[group]
    mod = importlib.import_module(mod_name)
    cc = CC(module_name(group))
    cc.output_dir = str(out_dir)
    cc.verbose = False
    cc.target_cpu = "host" if cpu_key() else ""  # "": generic x86-64 (see gcs.kernels.cpu_key)
    for name, (fn, sig) in exports.items():
        cc.export(name, sig)(getattr(mod, fn).py_func)
    digest = source_hash(group)

    def source_hash_fn():
        return digest

    cc.export("source_hash", "i8()")(source_hash_fn)
    cc.compile()
    return out_dir


def main(argv=None) -> int:
    import warnings

    warnings.filterwarnings("ignore", module="numba")  # pycc's own deprecation notice
    out = Path(__file__).resolve().parent
    for group in (argv or sys.argv[1:]) or GROUPS:
        build(group, out)
        print(f"built gcs.{module_name(group)} ({group} kernels)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
