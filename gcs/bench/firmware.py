"""`gcs bench firmware`: cost of one 1 kHz tick of the C flight core, counted in
instructions with valgrind's callgrind on the host build (exact and repeatable), with a
per-module split, and the Cortex-M4F image's section sizes.

The tick (firmware/bench/fc_bench.c, parameter set crazyflie2): EKF prediction, three
scalar updates (UWB TOA, UWB TDOA, laser), POLY7 trajectory evaluation in the
commander, flatness, SE(3), saturations, power distribution (and the Madgwick AHRS,
which the core runs beside the EKF). Targets (issue 4): <= 20 000 instructions per
tick; text + rodata <= 64 KiB; data + bss <= 32 KiB.
"""

from __future__ import annotations

import json
import re
import shutil
import subprocess
import tempfile
from pathlib import Path

NAME = "firmware"
HELP = "instructions per 1 kHz flight-core tick (callgrind) and Cortex-M4 image sizes"

ROOT = Path(__file__).resolve().parents[2]
HOST_BUILD = ROOT / "build" / "firmware"
M4_BUILD = ROOT / "build" / "firmware-m4"

# module -> functions whose inclusive cost belongs to it (no LTO: public functions of
# other translation units are never inlined into the callers)
MODULES = {
    "ekf_predict": ["fc_ekf_predict"],
    "ekf_updates": ["fc_ekf_update_toa", "fc_ekf_update_tdoa", "fc_ekf_update_laser"],
    "trajectory_commander": ["fc_commander_update"],
    "flatness": ["fc_flatness"],
    "se3": ["fc_se3_update"],
    "saturation": ["fc_sat_thrust", "fc_sat_torque"],
    "power_distribution": ["fc_power_distribute"],
    "madgwick": ["fc_madgwick_update"],
}
# the core's entry points called once per tick by the driver
CORE_ENTRIES = [
    "fc_core_feed_imu",
    "fc_core_feed_uwb_toa",
    "fc_core_feed_uwb_tdoa",
    "fc_core_feed_laser",
    "fc_core_heartbeat",
    "fc_core_tick",
    "fc_core_motors",
    "fc_core_setpoint",
]
TARGET_INSTRUCTIONS = 20_000
TARGET_FLASH = 64 * 1024
TARGET_RAM = 32 * 1024


def add_arguments(p) -> None:
    p.add_argument("--ticks", type=int, default=1000, help="ticks counted (default 1000)")
    p.add_argument("--no-build", action="store_true", help="use the existing builds")


def _run(cmd, **kw) -> subprocess.CompletedProcess:
    return subprocess.run(cmd, check=True, capture_output=True, text=True, **kw)


def _build_host() -> Path:
    _run(["cmake", "-S", str(ROOT / "firmware"), "-B", str(HOST_BUILD), "-DCMAKE_BUILD_TYPE=Release"])
    _run(["cmake", "--build", str(HOST_BUILD), "--target", "fc_bench", "-j", "2"])
    return HOST_BUILD / "fc_bench"


def _build_m4() -> Path | None:
    if shutil.which("arm-none-eabi-gcc") is None:
        return None
    _run(
        [
            "cmake", "-S", str(ROOT / "firmware"), "-B", str(M4_BUILD), "-DCMAKE_BUILD_TYPE=Release",
            f"-DCMAKE_TOOLCHAIN_FILE={ROOT / 'firmware' / 'cmake' / 'arm-none-eabi.cmake'}",
        ]
    )
    _run(["cmake", "--build", str(M4_BUILD), "--target", "fc_m4.elf", "-j", "2"])
    return M4_BUILD / "fc_m4.elf"


def _inclusive_costs(out_file: Path) -> tuple[int, dict[str, int]]:
    text = _run(["callgrind_annotate", "--inclusive=yes", "--threshold=100", str(out_file)]).stdout
    total = None
    costs: dict[str, int] = {}
    for line in text.splitlines():
        m = re.match(r"\s*([\d,]+)\s+(?:\([^)]*\)\s+)?(\S.*)$", line)
        if not m:
            continue
        n = int(m.group(1).replace(",", ""))
        rest = m.group(2)
        if rest.startswith("PROGRAM TOTALS"):
            total = n
            continue
        fm = re.match(r"[^:]*:([A-Za-z_][\w.]*)", rest)
        if fm:
            name = fm.group(1).split(".")[0]
            costs[name] = max(costs.get(name, 0), n)
    if total is None:
        raise RuntimeError("callgrind_annotate printed no PROGRAM TOTALS")
    return total, costs


def _callgrind(bench: Path, ticks: int) -> dict:
    if shutil.which("valgrind") is None:
        raise RuntimeError("valgrind is not installed (apt-get install valgrind)")
    info = json.loads(_run([str(bench), str(ticks)]).stdout)
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "callgrind.out"
        _run(
            [
                "valgrind", "--tool=callgrind", f"--callgrind-out-file={out}",
                "--collect-atstart=no", "--toggle-collect=bench_ticks", str(bench), str(ticks),
            ]
        )
        total, costs = _inclusive_costs(out)
    core = sum(costs.get(f, 0) for f in CORE_ENTRIES)
    modules = {m: round(sum(costs.get(f, 0) for f in fs) / ticks, 1) for m, fs in MODULES.items()}
    modules["core_glue"] = round(core / ticks - sum(modules.values()), 1)
    return {
        "instructions_per_tick": round(core / ticks, 1),
        "per_module": modules,
        "driver_instructions_per_tick": round((total - core) / ticks, 1),
        "ticks": ticks,
        "mode": info.get("mode"),
        "scalar_updates_per_tick": info.get("scalar_updates_per_tick"),
        "rejected_per_tick": info.get("rejected_per_tick"),
        "target_instructions_per_tick": TARGET_INSTRUCTIONS,
        "within_target": core / ticks <= TARGET_INSTRUCTIONS,
    }


def _sizes(elf: Path) -> dict:
    text = _run(["arm-none-eabi-size", "-A", str(elf)]).stdout
    sec = {}
    for line in text.splitlines():
        parts = line.split()
        if len(parts) >= 2 and parts[0].startswith(".") and parts[1].isdigit():
            sec[parts[0]] = int(parts[1])
    code = sec.get(".isr_vector", 0) + sec.get(".text", 0) + sec.get(".ARM.exidx", 0)
    rodata = sec.get(".rodata", 0)
    data, bss = sec.get(".data", 0), sec.get(".bss", 0)
    return {
        "elf": str(elf.relative_to(ROOT)) if elf.is_relative_to(ROOT) else str(elf),
        "text": code,
        "rodata": rodata,
        "data": data,
        "bss": bss,
        "flash_text_rodata": code + rodata,
        "ram_data_bss": data + bss,
        "target_flash": TARGET_FLASH,
        "target_ram": TARGET_RAM,
        "within_target": code + rodata <= TARGET_FLASH and data + bss <= TARGET_RAM,
        "cflags": "-mcpu=cortex-m4 -mthumb -mfpu=fpv4-sp-d16 -mfloat-abi=hard -O3",
    }


def run(args) -> dict:
    ticks = getattr(args, "ticks", 1000)
    no_build = getattr(args, "no_build", False)
    if ticks <= 0:
        raise ValueError("--ticks must be positive")
    bench = HOST_BUILD / "fc_bench" if no_build else _build_host()
    result = {"params": "crazyflie2", "host_build": "Release (-O3), x86-64, valgrind callgrind"}
    result.update(_callgrind(bench, ticks))
    elf = (M4_BUILD / "fc_m4.elf" if no_build else _build_m4())
    if elf is not None and elf.exists():
        result["m4"] = _sizes(elf)
    else:
        result["m4"] = {"elf": None, "note": "arm-none-eabi-gcc not found: Cortex-M4 build skipped"}
    return result
