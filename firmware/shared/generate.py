"""Generate the C header of the facts C and Python share (firmware/shared/facts.toml).

Run by the firmware build (firmware/CMakeLists.txt) into the build tree; nothing
generated is committed. The Python side reads facts.toml itself (gcs/facts.py).

    python generate.py --out BUILD/shared

Writes OUT/fc_shared.h (only when its text changes, so a re-run rebuilds nothing).
Every value is checked for its type and range first; the build fails naming the key.
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import tomllib
from pathlib import Path

HERE = Path(__file__).resolve().parent
FACTS = HERE / "facts.toml"


class FactError(ValueError):
    pass


def load(path: Path = FACTS) -> dict:
    with open(path, "rb") as f:
        return tomllib.load(f)


def _c_float(x) -> str:
    """A float32 literal that keeps the written digits (-Wdouble-promotion clean)."""
    if isinstance(x, bool) or not isinstance(x, (int, float)):
        raise FactError(f"not a number: {x!r}")
    text = repr(float(x)) + "f"
    return f"({text})" if text.startswith("-") else text


def _c_double(x) -> str:
    if isinstance(x, bool) or not isinstance(x, (int, float)):
        raise FactError(f"not a number: {x!r}")
    text = repr(float(x))
    return f"({text})" if text.startswith("-") else text


def _c_name(s: str) -> str:
    return "".join(ch if ch.isalnum() else "_" for ch in s).upper()


def _int(sec: dict, key: str, lo: int, hi: int) -> int:
    v = sec[key]
    if isinstance(v, bool) or not isinstance(v, int) or not lo <= v <= hi:
        raise FactError(f"{key}: {v!r} is not an integer in [{lo}, {hi}]")
    return v


def _names(sec: dict, key: str) -> list[str]:
    v = sec[key]
    if not isinstance(v, list) or not v or not all(isinstance(s, str) and s for s in v):
        raise FactError(f"{key}: a non-empty list of names")
    if len(set(v)) != len(v):
        raise FactError(f"{key}: names repeat")
    return v


def _enum_lines(prefix: str, names: list[str]) -> list[str]:
    out = [f"#define {prefix}_{_c_name(n)} {i}" for i, n in enumerate(names)]
    out += [f'#define {prefix}_NAME_{_c_name(n)} "{n}"' for n in names]
    out.append(f"#define {prefix}_COUNT {len(names)}")
    out.append(f"#define {prefix}_NAMES {{" + ", ".join(f'"{n}"' for n in names) + "}")
    return out


def _int_defines(sec: dict, rows) -> list[str]:
    """`#define FC_SHARED_<NAME> <value>` for (NAME, key, lo, hi) rows, each checked."""
    return [f"#define FC_SHARED_{name} {_int(sec, key, lo, hi)}" for name, key, lo, hi in rows]


def _mavlink(m: dict) -> list[str]:
    return [
        *_int_defines(m, (("AUTOPILOT_COMPID", "autopilot_compid", 1, 255),
                          ("TRUTH_COMPID", "truth_compid", 1, 255))),
        f"#define FC_SHARED_EMERGENCY_MAGIC {_c_float(_int(m, 'emergency_magic', 1, 1 << 24))}",
        *_int_defines(m, (("CUSTOM_MODE_MODE_BITS", "custom_mode_mode_bits", 1, 16),
                          ("CUSTOM_MODE_LINK_LOST_SHIFT", "custom_mode_link_lost_shift", 0, 31),
                          ("CUSTOM_MODE_LINK_LOST_BITS", "custom_mode_link_lost_bits", 1, 8),
                          ("CUSTOM_MODE_LANDED_SHIFT", "custom_mode_landed_shift", 0, 31))),
        *_enum_lines("FC_SHARED_MODE", _names(m, "modes")),
        f'#define FC_SHARED_CAPACITY_PARAM "{_param_id(m["capacity_param"])}"',
    ]


def _param_id(s) -> str:
    if not isinstance(s, str) or not 0 < len(s) <= 16 or not s.isascii():
        raise FactError(f"capacity_param: {s!r} is not a MAVLink param_id (1..16 ASCII characters)")
    return s


def _trajectory(t: dict) -> list[str]:
    return [
        *_int_defines(t, (("TRAJ_CAPACITY", "capacity", 1, 4096), ("PIECE_COEFFS", "piece_coeffs", 8, 8))),
        *_enum_lines("FC_SHARED_PIECE", _names(t, "piece_types")),
        f"#define FC_SHARED_PIECE_MAX_DURATION {_c_float(t['piece_max_duration_s'])}",
        f"#define FC_SHARED_TRAJ_MAX_TOTAL_US {_int(t, 'max_total_us', 1, 2**32 - 1)}u",
    ]


def _acceptance(a: dict) -> list[str]:
    out = []
    for key in ("speed", "acceleration", "jerk", "snap", "yaw", "yaw_rate", "yaw_acceleration"):
        out.append(f"#define FC_SHARED_LIMIT_{key.upper()} {_c_float(a['limit_' + key])}")
    for end in ("min", "max"):
        box = a[f"limit_volume_{end}"]
        if not isinstance(box, list) or len(box) != 3:
            raise FactError(f"limit_volume_{end}: three numbers (x, y, z)")
        for axis, v in zip("XYZ", box):
            out.append(f"#define FC_SHARED_LIMIT_VOLUME_{end.upper()}_{axis} {_c_float(v)}")
    out += [
        f"#define FC_SHARED_ACCEPT_SCALE_MAX {_c_float(a['scale_max'])}",
        f"#define FC_SHARED_ACCEPT_INTERVALS {_int(a, 'intervals', 1, 1024)}",
        f"#define FC_SHARED_ACCEPT_SETTLE_STEPS {_int(a, 'settle_steps', 1, 100000)}u",
        f"#define FC_SHARED_ACCEPT_SMOOTH_A {_c_float(a['smooth_a'])}",
        f"#define FC_SHARED_ACCEPT_SMOOTH_H {_c_float(a['smooth_h'])}",
    ]
    return out


def thrust_rule_gravity(tables: dict[str, dict]) -> float:
    """g of the acceptance's thrust rule |a + g e_z|: the gravity of the parameter sets
    (the resolved vehicle tables), which must all have the same, as the check has one."""
    values = {name: v["gravity"] for name, v in tables.items()}
    if len(set(values.values())) != 1:
        raise FactError(f"vehicles: the thrust rule of [acceptance] has one g, the sets' gravity differ: {values}")
    return next(iter(values.values()))


def _params(p: dict) -> list[str]:
    sets = p["gain_sets"]
    names = [g["name"] for g in sets]
    if len(set(names)) != len(names):
        raise FactError("params.gain_sets: names repeat")
    if p["default_gain_set"] not in names:
        raise FactError(f"params.default_gain_set: {p['default_gain_set']!r} is not a gain set")
    rows = ", ".join("{" + f'"{g["name"]}", ' + ", ".join(_c_float(g[k]) for k in ("kp", "kv", "kr", "kw")) + "}"
                     for g in sets)
    default = sets[names.index(p["default_gain_set"])]
    out = [*_enum_lines("FC_SHARED_PARAM_SET", _names(p, "sets")),
           *_enum_lines("FC_SHARED_CONTROLLER", _names(p, "controllers")),
           *_enum_lines("FC_SHARED_ROTOR_CONTROL", _names(p, "rotor_controls")),
           "/* {name, kp, kv, kr, kw}: initialiser of fc_gain_set[] (fc_params.h) */",
           f"#define FC_SHARED_GAIN_SETS {{{rows}}}",
           f'#define FC_SHARED_DEFAULT_GAIN_SET "{default["name"]}"']
    out += [f"#define FC_SHARED_DEFAULT_GAIN_{k.upper()} {_c_float(default[k])}" for k in ("kp", "kv", "kr", "kw")]
    return out + _vehicle_lines(p)


# The keys of a vehicle table ([params.vehicles.NAME]; the sub-tables' keys in order).
VEHICLE_KEYS = ("mass", "gravity", "inertia", "arm", "drag", "k_thrust", "b_torque", "rotors",
                "omega_min", "omega_max", "pwm", "rotor_wn", "rotor_zeta", "sat_eps", "sat_n",
                "rotor_ctrl_ticks", "tick_us", "motor", "rotor_pid", "rotor_mrac", "lqr")
MOTOR_KEYS = ("R", "J_plus", "J_minus", "b", "Kt", "Ke", "L", "U_max")  # fc_dc_motor
ROTOR_PID_KEYS = ("K", "Ti", "Td", "N", "gamma", "beta")  # fc_pid_gains, then the u bounds
ROTOR_MRAC_KEYS = ("gamma_u", "gamma_y", "omega_m", "xi_m", "alpha")  # fc_mrac_params
LQR_SHAPES = {"q": (8,), "qi": (12,), "r": (4,), "k": (4, 8), "ki": (4, 12)}
ROTOR_LAYOUTS = {"x": "FC_ROTORS_X", "+": "FC_ROTORS_PLUS"}


def vehicles(p: dict) -> dict[str, dict]:
    """The vehicle tables by set, `base` resolved (its keys, replaced by the set's own),
    each checked for its keys; in the order of params.sets."""
    tables, out = p["vehicles"], {}
    if list(tables) != _names(p, "sets"):
        raise FactError(f"vehicles: the tables {list(tables)} are not the sets {p['sets']} in that order")
    for name, own in tables.items():
        base = own.get("base")
        if base is not None and base not in out:
            raise FactError(f"vehicles.{name}.base: {base!r} is no set before it")
        v = {**(out[base] if base else {}), **{k: x for k, x in own.items() if k != "base"}}
        if set(v) != set(VEHICLE_KEYS):
            raise FactError(f"vehicles.{name}: keys {sorted(v)} are not {sorted(VEHICLE_KEYS)}")
        for key, keys in (("motor", MOTOR_KEYS), ("rotor_pid", ROTOR_PID_KEYS), ("rotor_mrac", ROTOR_MRAC_KEYS),
                          ("lqr", tuple(LQR_SHAPES))):
            if not isinstance(v[key], dict) or tuple(v[key]) != keys:
                raise FactError(f"vehicles.{name}.{key}: the keys {', '.join(keys)} in this order")
        if v["rotors"] not in ROTOR_LAYOUTS:
            raise FactError(f"vehicles.{name}.rotors: {v['rotors']!r} is not one of {', '.join(ROTOR_LAYOUTS)}")
        out[name] = v
    return out


def _c_floats(x, shape: tuple[int, ...], where: str) -> str:
    """A brace initialiser of float32 literals of the given shape."""
    if not isinstance(x, list) or len(x) != shape[0]:
        raise FactError(f"{where}: {shape[0]} values")
    if len(shape) == 1:
        return "{" + ", ".join(_c_float(v) for v in x) + "}"
    return "{" + ", ".join(_c_floats(row, shape[1:], where) for row in x) + "}"


def _pair(x, where: str) -> list:
    if not isinstance(x, list) or len(x) != 2:
        raise FactError(f"{where}: two values")
    return x


def _c_b_torque(v: dict, where: str) -> str:
    b = v["b_torque"]
    if isinstance(b, dict):  # b/k: the float32 product as written (b = over_k * k)
        if list(b) != ["over_k"]:
            raise FactError(f"{where}.b_torque: a number or {{over_k = ...}}")
        return f"({_c_float(b['over_k'])} * {_c_float(v['k_thrust'])})"
    return _c_float(b)


def _vehicle_initialiser(name: str, v: dict) -> str:
    """Designated initialisers of fc_params (fc_params.h) for one vehicle table."""
    w = f"vehicles.{name}"
    lqr = v["lqr"]
    fields = [f".{k} = {_c_float(v[k])}" for k in ("mass", "gravity", "arm", "k_thrust", "omega_min",
                                                   "omega_max", "rotor_wn", "rotor_zeta", "sat_eps")]
    fields += [f".inertia = {_c_floats(v['inertia'], (3,), w + '.inertia')}",
               f".drag = {_c_floats(v['drag'], (3,), w + '.drag')}",
               f".b_torque = {_c_b_torque(v, w)}",
               f".rotors = {ROTOR_LAYOUTS[v['rotors']]}",
               ".pwm_c1 = {}, .pwm_c2 = {}".format(*(_c_float(c) for c in _pair(v["pwm"], w + ".pwm"))),
               f".sat_n = {_int(v, 'sat_n', 1, 8)}",
               f".rotor_ctrl_ticks = {_int(v, 'rotor_ctrl_ticks', 1, 1000)}u",
               f".tick_us = {_int(v, 'tick_us', 100, 100000)}u",
               f".motor = {_c_floats([v['motor'][k] for k in MOTOR_KEYS], (8,), w + '.motor')}",
               ".pid_rotor = {" + ", ".join(_c_float(v["rotor_pid"][k]) for k in ROTOR_PID_KEYS)
               + ", -FC_PID_NO_LIMIT, FC_PID_NO_LIMIT}",
               f".mrac_rotor = {_c_floats([v['rotor_mrac'][k] for k in ROTOR_MRAC_KEYS], (5,), w + '.rotor_mrac')}"]
    for c_name, key in (("lqr_q", "q"), ("lqri_q", "qi"), ("lqr_r", "r"), ("lqr_k", "k"), ("lqri_k", "ki")):
        fields.append(f".{c_name} = {_c_floats(lqr[key], LQR_SHAPES[key], f'{w}.lqr.{key}')}")
    return f"#define FC_SHARED_VEHICLE_{_c_name(name)} \\\n    " + ", \\\n    ".join(fields)


def _vehicle_lines(p: dict) -> list[str]:
    tables = vehicles(p)
    out = ["/* Each set's vehicle numbers as designated initialisers of fc_params (fc_params.h:",
           " * FC_PID_NO_LIMIT bounds the rotor PID's output, the actuator clips it). */"]
    out += [_vehicle_initialiser(name, v) for name, v in tables.items()]
    return out + ["/* g of the acceptance's thrust rule (fc_accept.h): the sets' gravity */",
                  f"#define FC_SHARED_ACCEPT_GRAVITY {_c_float(thrust_rule_gravity(tables))}"]


RLS_KEYS = (("delta", "lambda"), ("delta", "lambda", "c1", "c2"))  # (4.12), (4.13)


def rls_tables(r: dict) -> dict[str, dict]:
    """The Table 4.4 parameter tables by name, each checked: delta > 0, lambda in
    (0, 1], and for the constant-trace form c1 > 0, c2 >= 0."""
    tables = r["table_4_4"]
    if not isinstance(tables, dict) or not tables:
        raise FactError("table_4_4: tables of delta, lambda (and c1, c2)")
    for name, v in tables.items():
        if not isinstance(v, dict) or tuple(v) not in RLS_KEYS:
            raise FactError(f"table_4_4.{name}: the keys delta, lambda (and c1, c2) in this order")
        for key, x in v.items():
            _c_float(x)
            ok = {"delta": x > 0, "lambda": 0 < x <= 1, "c1": x > 0, "c2": x >= 0}[key]
            if not ok:
                raise FactError(f"table_4_4.{name}.{key}: {x!r} is out of range")
    return tables


def _rls(r: dict) -> list[str]:
    out = ["/* {delta, lambda, c1, c2}: initialisers of fc_rls_params (fc_rls.h; c1 0: (4.12)) */"]
    for name, v in rls_tables(r).items():
        row = [v["delta"], v["lambda"], v.get("c1", 0.0), v.get("c2", 0.0)]
        out.append(f"#define FC_SHARED_RLS_{_c_name(name)} {{" + ", ".join(_c_float(x) for x in row) + "}")
    return out


def _uwb(u: dict) -> list[str]:
    rows = u["anchors_table_6_1"]
    if not isinstance(rows, list) or not rows or any(not isinstance(r, list) or len(r) != 3 for r in rows):
        raise FactError("uwb.anchors_table_6_1: a list of [x, y, z]")
    body = ", ".join("{" + ", ".join(_c_double(v) for v in r) + "}" for r in rows)
    return [f"#define FC_SHARED_UWB_RANGE_SIGMA_M {_c_float(u['range_sigma_m'])}",
            f"#define FC_SHARED_UWB_ANCHOR_COUNT {len(rows)}",
            "/* double [FC_SHARED_UWB_ANCHOR_COUNT][3], m, world ENU */",
            f"#define FC_SHARED_UWB_ANCHORS_TABLE_6_1 {{{body}}}"]


def _battery(b: dict) -> list[str]:
    keys = ("capacity_mah", "nominal_v", "full_v", "empty_v", "hover_endurance_s", "low_v")
    if not b["empty_v"] < b["low_v"] < b["full_v"]:
        raise FactError("empty_v < low_v < full_v")
    return [f"#define FC_SHARED_BATTERY_{k.upper()} {_c_double(b[k])}" for k in keys]


def header(facts: dict, source: Path = FACTS) -> str:
    sections = (("mavlink", _mavlink), ("trajectory", _trajectory), ("acceptance", _acceptance),
                ("params", _params), ("rls", _rls), ("uwb", _uwb), ("battery", _battery))
    lines = ["/* Generated by firmware/shared/generate.py from firmware/shared/facts.toml:",
             " * do not edit (the comments there say where each value comes from). */",
             "#ifndef FC_SHARED_H", "#define FC_SHARED_H", ""]
    for name, emit in sections:
        try:
            body = emit(facts[name])
        except KeyError as exc:
            raise FactError(f"{source}: [{name}] has no {exc.args[0]}") from None
        except FactError as exc:
            raise FactError(f"{source}: [{name}] {exc}") from None
        lines += [f"/* [{name}] */", *body, ""]
    lines.append("#endif")
    return "\n".join(lines) + "\n"


def write_if_changed(path: Path, text: str) -> None:
    if path.exists() and path.read_text() == text:
        return
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=".fc_shared.")
    with os.fdopen(fd, "w") as f:
        f.write(text)
    os.replace(tmp, path)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", required=True, type=Path)
    ap.add_argument("--facts", type=Path, default=FACTS)
    args = ap.parse_args(argv)
    try:
        text = header(load(args.facts), args.facts)
    except (FactError, tomllib.TOMLDecodeError, OSError) as exc:
        print(f"generate.py: {exc}", file=sys.stderr)
        return 1
    write_if_changed(args.out / "fc_shared.h", text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
