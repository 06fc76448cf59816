"""Facts shared by the flight core and the ground have one source
(firmware/shared/facts.toml): the C header generated from it, compiled and run, gives
the values gcs.facts reads; a bad file fails the generator naming the key."""
import json
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from gcs import facts
from gcs.link import acceptance, dialect
from gcs.model.rls import TABLE_4_4
from gcs.model.rotor_control import MracParams, RotorPidGains, voltage_max
from gcs.sitl import UWB_ANCHORS_TABLE_6_1

REPO = Path(__file__).resolve().parents[1]
GENERATOR = REPO / "firmware" / "shared" / "generate.py"

PROGRAM = r"""
#include <stdio.h>
#include "fc_shared.h"
typedef struct { const char *name; float kp, kv, kr, kw; } gain_set;
static const double anchors[FC_SHARED_UWB_ANCHOR_COUNT][3] = FC_SHARED_UWB_ANCHORS_TABLE_6_1;
static const gain_set gains[] = FC_SHARED_GAIN_SETS;
static const char *const modes[] = FC_SHARED_MODE_NAMES;
static const char *const pieces[] = FC_SHARED_PIECE_NAMES;
static const char *const controllers[] = FC_SHARED_CONTROLLER_NAMES;
static const float limits[] = {
    FC_SHARED_LIMIT_SPEED, FC_SHARED_LIMIT_ACCELERATION, FC_SHARED_LIMIT_JERK, FC_SHARED_LIMIT_SNAP,
    FC_SHARED_LIMIT_YAW, FC_SHARED_LIMIT_YAW_RATE, FC_SHARED_LIMIT_YAW_ACCELERATION,
    FC_SHARED_LIMIT_VOLUME_MIN_X, FC_SHARED_LIMIT_VOLUME_MIN_Y, FC_SHARED_LIMIT_VOLUME_MIN_Z,
    FC_SHARED_LIMIT_VOLUME_MAX_X, FC_SHARED_LIMIT_VOLUME_MAX_Y, FC_SHARED_LIMIT_VOLUME_MAX_Z,
    FC_SHARED_ACCEPT_SCALE_MAX, FC_SHARED_ACCEPT_SMOOTH_A, FC_SHARED_ACCEPT_SMOOTH_H};
static const float rls[2][4] = {FC_SHARED_RLS_RLS, FC_SHARED_RLS_CT_RLS};
static void names(const char *key, const char *const *v, int n) {
    printf("\"%s\": [", key);
    for (int i = 0; i < n; i++) printf("%s\"%s\"", i ? ", " : "", v[i]);
    printf("], ");
}
int main(void) {
    printf("{\"anchors\": [");
    for (int i = 0; i < FC_SHARED_UWB_ANCHOR_COUNT; i++)
        printf("%s[%.17g, %.17g, %.17g]", i ? ", " : "", anchors[i][0], anchors[i][1], anchors[i][2]);
    printf("], \"gains\": {");
    for (unsigned i = 0; i < sizeof gains / sizeof gains[0]; i++)
        printf("%s\"%s\": [%.9g, %.9g, %.9g, %.9g]", i ? ", " : "", gains[i].name,
               (double)gains[i].kp, (double)gains[i].kv, (double)gains[i].kr, (double)gains[i].kw);
    printf("}, \"limits\": [");
    for (unsigned i = 0; i < sizeof limits / sizeof limits[0]; i++)
        printf("%s%.9g", i ? ", " : "", (double)limits[i]);
    printf("], \"intervals\": %d, \"settle\": %u, ", FC_SHARED_ACCEPT_INTERVALS, FC_SHARED_ACCEPT_SETTLE_STEPS);
    printf("\"gravity\": %.9g, \"rls\": [", (double)FC_SHARED_ACCEPT_GRAVITY);
    for (int i = 0; i < 2; i++)
        printf("%s[%.9g, %.9g, %.9g, %.9g]", i ? ", " : "", (double)rls[i][0], (double)rls[i][1], (double)rls[i][2],
               (double)rls[i][3]);
    printf("], ");
    names("modes", modes, FC_SHARED_MODE_COUNT);
    names("pieces", pieces, FC_SHARED_PIECE_COUNT);
    names("controllers", controllers, FC_SHARED_CONTROLLER_COUNT);
    printf("\"capacity\": %d, \"hold\": %d, \"autopilot\": %d, \"truth\": %d, \"magic\": %.9g, "
           "\"speed\": %.9g, \"volume_min_z\": %.9g, \"landed_shift\": %d, \"param\": \"%s\"}\n",
           FC_SHARED_TRAJ_CAPACITY, FC_SHARED_PIECE_HOLD, FC_SHARED_AUTOPILOT_COMPID,
           FC_SHARED_TRUTH_COMPID, (double)FC_SHARED_EMERGENCY_MAGIC, (double)FC_SHARED_LIMIT_SPEED,
           (double)FC_SHARED_LIMIT_VOLUME_MIN_Z, FC_SHARED_CUSTOM_MODE_LANDED_SHIFT, FC_SHARED_CAPACITY_PARAM);
    return 0;
}
"""


def _generate(out: Path, facts_file: Path | None = None):
    cmd = [sys.executable, str(GENERATOR), "--out", str(out)]
    if facts_file is not None:
        cmd += ["--facts", str(facts_file)]
    return subprocess.run(cmd, capture_output=True, text=True)


@pytest.mark.skipif(shutil.which("cc") is None, reason="needs a C compiler")
def test_the_generated_header_compiles_to_the_values_python_reads(tmp_path):
    assert _generate(tmp_path).returncode == 0
    (tmp_path / "p.c").write_text(PROGRAM)
    subprocess.run(["cc", "-std=c11", "-Wall", "-Wextra", "-Werror", "-Wdouble-promotion", "-Wfloat-conversion",
                    "-I", str(tmp_path), "-o", str(tmp_path / "p"), str(tmp_path / "p.c")], check=True)
    c = json.loads(subprocess.run([str(tmp_path / "p")], capture_output=True, text=True, check=True).stdout)
    assert [tuple(r) for r in c["anchors"]] == list(UWB_ANCHORS_TABLE_6_1) == list(facts.UWB_ANCHORS_TABLE_6_1)
    assert set(c["gains"]) == set(facts.GAIN_SETS)
    for name, vals in c["gains"].items():
        assert vals == pytest.approx(facts.GAIN_SETS[name], rel=1e-7)  # float32 of the same number
    assert c["modes"] == dialect.MODES and tuple(c["pieces"]) == facts.PIECE_TYPES
    assert tuple(c["controllers"]) == facts.CONTROLLERS
    assert c["capacity"] == acceptance.CAPACITY and c["hold"] == facts.HOLD
    assert (c["autopilot"], c["truth"], c["magic"]) == (dialect.AUTOPILOT_COMPID, dialect.TRUTH_COMPID,
                                                          dialect.EMERGENCY_MAGIC)
    lim = acceptance.DEFAULT_LIMITS  # the acceptance limits of both sides (fc_accept.h names these)
    assert c["limits"] == pytest.approx([lim.speed, lim.acceleration, lim.jerk, lim.snap, lim.yaw, lim.yaw_rate,
                                         lim.yaw_acceleration, *lim.volume_min, *lim.volume_max,
                                         acceptance.SCALE_MAX, lim.smooth_a, lim.smooth_h], rel=1e-7)
    assert (c["intervals"], c["settle"]) == (acceptance.INTERVALS, acceptance.SETTLE_STEPS)
    assert c["speed"] == lim.speed and c["volume_min_z"] == lim.volume_min[2]
    assert c["landed_shift"] == facts.CUSTOM_MODE_LANDED_SHIFT and c["param"] == facts.CAPACITY_PARAM
    # the thrust rule's g is the parameter sets' gravity, written once ([params.vehicles.*])
    assert c["gravity"] == pytest.approx(acceptance.GRAVITY, rel=1e-7)
    assert {v["gravity"] for v in facts.VEHICLES.values()} == {acceptance.GRAVITY}
    # Table 4.4 as gcs.model.rls runs it; a table without c1, c2 is (4.12), c1 = 0 in C
    table = [(p.delta, p.lam, p.c1 or 0.0, p.c2 or 0.0) for p in (TABLE_4_4["rls"], TABLE_4_4["ct-rls"])]
    assert np.allclose(c["rls"], table, rtol=1e-7, atol=0.0)


def test_a_bad_facts_file_fails_naming_the_key(tmp_path):
    text = (REPO / "firmware" / "shared" / "facts.toml").read_text().replace("capacity = 64", "capacity = 0")
    bad = tmp_path / "facts.toml"
    bad.write_text(text)
    r = _generate(tmp_path / "out", bad)
    assert r.returncode == 1 and "[trajectory] capacity: 0" in r.stderr
    assert not (tmp_path / "out" / "fc_shared.h").exists()


@pytest.mark.parametrize("old, new, message", [
    ("mass = 0.027", "mas = 0.027", "[params] vehicles.crazyflie2: keys"),
    ('base = "crazyflie2"', 'base = "cf3"', "[params] vehicles.thesis.base: 'cf3' is no set before it"),
    ('rotors = "x"', 'rotors = "h"', "[params] vehicles.crazyflie2.rotors: 'h' is not one of x, +"),
    ("b_torque = 1.0e-9", "b_torque = 1.0e-9\ngravity = 9.8",
     "[params] vehicles: the thrust rule of [acceptance] has one g, the sets' gravity differ"),
    ("lambda = 0.95", "lambda = 1.5", "[rls] table_4_4.ct-rls.lambda: 1.5 is out of range"),
    ("c2 = 1e-2", "", "[rls] table_4_4.ct-rls: the keys delta, lambda (and c1, c2) in this order"),
])
def test_a_bad_vehicle_table_fails_naming_the_key(tmp_path, old, new, message):
    text = (REPO / "firmware" / "shared" / "facts.toml").read_text()
    assert old in text
    bad = tmp_path / "facts.toml"
    bad.write_text(text.replace(old, new, 1))
    r = _generate(tmp_path / "out", bad)
    assert r.returncode == 1 and message in r.stderr, r.stderr
    assert not (tmp_path / "out" / "fc_shared.h").exists()


def test_custom_mode_decodes_by_the_shared_layout():
    word = (facts.MODES.index("hover") | (2 << facts.CUSTOM_MODE_LINK_LOST_SHIFT)
            | (1 << facts.CUSTOM_MODE_LANDED_SHIFT))
    assert dialect.decode_custom_mode(word) == {"mode": "hover", "link_lost": 2, "landed": True}


VEHICLE_PROGRAM = r"""
#include <stdio.h>
#include "fc_params.h"
static void row(const char *key, const float *v, int n) {
    printf("\"%s\": [", key);
    for (int i = 0; i < n; i++) printf("%s%.9g", i ? ", " : "", (double)v[i]);
    printf("], ");
}
int main(int argc, char **argv) {
    const fc_params *p = fc_params_by_name(argc > 1 ? argv[1] : "");
    if (!p) return 2;
    const float *m = &p->motor.R;
    printf("{");
    row("body", (const float[]){p->mass, p->gravity, p->arm, p->k_thrust, p->b_torque, p->omega_min,
                                p->omega_max, p->pwm_c1, p->pwm_c2, p->rotor_wn, p->rotor_zeta, p->sat_eps}, 12);
    row("inertia", p->inertia, 3);
    row("drag", p->drag, 3);
    row("motor", m, 8);
    row("pid", &p->pid_rotor.k, 6);
    row("mrac", &p->mrac_rotor.gamma_u, 5);
    row("lqr_k", &p->lqr_k[0][0], 32);
    row("lqri_k", &p->lqri_k[0][0], 48);
    row("lqr_q", p->lqr_q, 8);
    printf("\"ints\": [%d, %d, %u, %u]}\n", p->sat_n, (int)p->rotors, p->rotor_ctrl_ticks, p->tick_us);
    return 0;
}
"""


@pytest.mark.skipif(shutil.which("cc") is None, reason="needs a C compiler")
@pytest.mark.parametrize("name", facts.PARAM_SETS)
def test_the_core_flies_the_vehicle_numbers_python_reads(tmp_path, name):
    """fc_params.c, compiled with the generated header, holds the float32 of every number
    gcs.model.params has for the set (one table in facts.toml, no copy on either side)."""
    from gcs.model.params import get_params

    assert _generate(tmp_path).returncode == 0
    (tmp_path / "v.c").write_text(VEHICLE_PROGRAM)
    inc = REPO / "firmware" / "include"
    subprocess.run(["cc", "-std=c11", "-Wall", "-Wextra", "-Werror", "-I", str(tmp_path), "-I", str(inc),
                    "-o", str(tmp_path / "v"), str(tmp_path / "v.c"), str(REPO / "firmware" / "src" / "fc_params.c")],
                   check=True)
    c = json.loads(subprocess.run([str(tmp_path / "v"), name], capture_output=True, text=True, check=True).stdout)
    p = get_params(name)
    f32 = lambda xs: np.ravel(np.asarray(xs, dtype=np.float64)).astype(np.float32).tolist()  # noqa: E731
    same = lambda key, xs: f32(c[key]) == f32(xs)  # noqa: E731  (%.9g round-trips a float32)
    # b = b/k * k: C's float32 product of the float32s, Python's double product (1 ulp)
    assert c["body"] == pytest.approx(f32([p.mass, p.gravity, p.arm, p.k, p.b, p.omega_min, p.omega_max,
                                           *p.duty_to_thrust, p.rotor_wn, p.rotor_zeta, p.thrust_margin]), rel=1e-7)
    assert same("inertia", p.inertia_diag) and same("drag", p.drag_diag)
    m = p.motor
    assert same("motor", [m.R, m.J_plus, m.J_minus, m.b, m.Kt, m.Ke, m.L, m.U_max])
    assert same("pid", list(p.rotor_pid.values())) and same("mrac", list(p.rotor_mrac.values()))
    assert same("lqr_k", p.lqr["k"]) and same("lqri_k", p.lqr["ki"]) and same("lqr_q", p.lqr["q"])
    assert c["ints"] == [p.inverted_thrust_order, ["x", "+"].index(p.configuration), 2, 1000]
    assert p.rotor_control_h == 0.002


ROTOR_PROGRAM = r"""
#include <stdio.h>
#include "fc_rotor_ctrl.h"
int main(int argc, char **argv) {
    const fc_params *p = fc_params_by_name(argc > 1 ? argv[1] : "");
    if (!p) return 2;
    const fc_rls_params *r = &p->rls_rotor;
    printf("{\"u_max\": %.9g, \"rls\": [%.9g, %.9g, %.9g, %.9g]}\n", (double)fc_rotor_voltage_of_duty(p, 1.0f),
           (double)r->delta, (double)r->lambda, (double)r->c1, (double)r->c2);
    return 0;
}
"""
ROTOR_SOURCES = ("fc_rotor_ctrl.c", "fc_pid.c", "fc_mrac.c", "fc_rls.c", "fc_power.c", "fc_vec3.c", "fc_params.c")


@pytest.mark.skipif(shutil.which("cc") is None, reason="needs a C compiler")
@pytest.mark.parametrize("name", facts.PARAM_SETS)
def test_the_core_runs_table_4_4_and_the_rotor_voltage_python_reads(tmp_path, name):
    """The core's rotor RLS is Table 4.4's constant-trace row and its U(d = 1) is the
    rotor laws' default u_max, voltage_max(): both from facts.toml, typed nowhere else."""
    assert _generate(tmp_path).returncode == 0
    (tmp_path / "r.c").write_text(ROTOR_PROGRAM)
    src = REPO / "firmware" / "src"
    subprocess.run(["cc", "-std=c11", "-Wall", "-Wextra", "-Werror", "-I", str(tmp_path),
                    "-I", str(REPO / "firmware" / "include"), "-o", str(tmp_path / "r"), str(tmp_path / "r.c"),
                    *(str(src / s) for s in ROTOR_SOURCES), "-lm"], check=True)
    c = json.loads(subprocess.run([str(tmp_path / "r"), name], capture_output=True, text=True, check=True).stdout)
    ct = TABLE_4_4["ct-rls"]
    assert c["rls"] == pytest.approx([ct.delta, ct.lam, ct.c1, ct.c2], rel=1e-7)
    assert c["u_max"] == pytest.approx(voltage_max(name), rel=1e-6)  # float32 against float64
    assert RotorPidGains().u_max == MracParams().u_max == voltage_max("crazyflie2")
    assert voltage_max(name) == pytest.approx(3.94, abs=0.005)  # 2.3's 3.7 V, corrected to Table A.1 at d = 1
