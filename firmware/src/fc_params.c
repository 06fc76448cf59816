/* Named parameter sets. Sources (docs/THESIS.md, "Parameters"):
 * mass (4.7)/(A.2); arm and b (A.4); k (A.2); rotor range 4.2/6.1; PWM map Table A.1;
 * saturations and PID gains 5.2 simulation study and Table 5.1; SE(3) gains 5.3;
 * smoothing filter (3.39)-(3.41); UWB 6.4 (c sigma); laser and flow 6.5.
 * Inertia: published Crazyflie 2.0 identification (the thesis gives none).
 * The numbers shared with the ground are in firmware/shared/facts.toml
 * ([params.vehicles.*]: FC_SHARED_VEHICLE_<SET>); the rest is here. */
#include "fc_params.h"

#include <string.h>

#define FC_PI 3.14159265358979f
#define FC_DEG (FC_PI / 180.0f)

/* The parameters of the core that the ground does not share (the vehicle's numbers
 * are FC_SHARED_VEHICLE_<SET>, generated from firmware/shared/facts.toml). */
#define FC_PARAMS_CORE_DEFAULTS \
    .rotor_control = FC_ROTOR_OPEN_LOOP, \
    .rls_rotor = FC_SHARED_RLS_CT_RLS, /* Table 4.4, constant trace (facts.toml [rls]) */ \
    /* SE(3) gains: the default named set (facts.toml params.default_gain_set). */ \
    .se3_kp = {FC_SHARED_DEFAULT_GAIN_KP, FC_SHARED_DEFAULT_GAIN_KP, FC_SHARED_DEFAULT_GAIN_KP}, \
    .se3_kv = {FC_SHARED_DEFAULT_GAIN_KV, FC_SHARED_DEFAULT_GAIN_KV, FC_SHARED_DEFAULT_GAIN_KV}, \
    .se3_kr = {FC_SHARED_DEFAULT_GAIN_KR, FC_SHARED_DEFAULT_GAIN_KR, FC_SHARED_DEFAULT_GAIN_KR}, \
    .se3_kw = {FC_SHARED_DEFAULT_GAIN_KW, FC_SHARED_DEFAULT_GAIN_KW, FC_SHARED_DEFAULT_GAIN_KW}, \
    /* Table 5.1: K, Ti, Td, N, gamma, beta, u_min, u_max ("-" = off: ti 0, no bounds) */ \
    .pid_thrust = {10.0f, 0.0f, 5.0f, 100.0f, 1.0f, 1.0f, -FC_PID_NO_LIMIT, FC_PID_NO_LIMIT}, \
    .pid_torque = {13.0f, 0.0f, 7.0f, 100.0f, 1.0f, 1.0f, -0.1f, 0.1f}, \
    .pid_x = {0.20f, 100.0f, 0.24f, 10.0f, 1.0f, 1.0f, -10.0f, 10.0f}, \
    .pid_y = {0.20f, 100.0f, 0.24f, 10.0f, 1.0f, 1.0f, -10.0f, 10.0f}, \
    .smooth_a = 7.5f, \
    .smooth_h = 0.02f, \
    .madgwick_beta = 0.1f, \
    .madgwick_zeta = 0.004f, \
    .ekf_acc_noise = 0.1f,    /* density incl. vibration; the sensor alone is ~0.003 */ \
    .ekf_gyro_noise = 0.005f, /* also absorbs the gyro bias, which is not a state */ \
    .ekf_p0_pos = 1.0f, \
    .ekf_p0_vel = 0.1f, \
    .ekf_p0_att = 0.05f, \
    .ekf_var_max_pos = 100.0f, \
    .ekf_var_max_vel = 100.0f, \
    .ekf_var_max_att = 10.0f, \
    .ekf_var_min = 1.0e-9f, \
    .uwb_sigma = FC_SHARED_UWB_RANGE_SIGMA_M, \
    .tdoa_sigma = 0.08f, \
    .mocap_sigma = 0.005f, \
    .laser_sigma = 0.003f, \
    .laser_alpha = 3.0f, \
    .laser_fov = 25.0f * FC_DEG, \
    .laser_max = 2.0f, \
    .flow_sigma = 0.3f, \
    .flow_alpha = 5.0f / 3.0f, \
    .flow_fov = 42.0f * FC_DEG, /* PMW3901 sensor on the Flow deck */ \
    .flow_npix = 30.0f, \
    .flow_max = 100.0f, \
    .takeoff_height_default = 1.0f, \
    .land_speed = 0.5f, \
    .land_min_duration = 1.0f, \
    .landed_height = 0.05f, \
    /* 3 s: three missed heartbeats of a standard ground station (QGroundControl, MAVSDK \
     * send 1 Hz; ours 10 Hz), so neither a third-party client nor a starved ground \
     * scheduler trips the failsafe; PX4's data-link-loss default is 10 s */ \
    .link_timeout_us = 3000000u, \
    .link_land_timeout_us = 5000000u, \
    .controller = FC_CONTROLLER_SE3, \
    .estimator = FC_ESTIMATOR_EKF

/* In the order of facts.toml params.sets (FC_SHARED_PARAM_SET_*). */
static const fc_params param_sets[FC_SHARED_PARAM_SET_COUNT] = {
    [FC_SHARED_PARAM_SET_CRAZYFLIE2] = {.name = FC_SHARED_PARAM_SET_NAME_CRAZYFLIE2,
                                        FC_SHARED_VEHICLE_CRAZYFLIE2, FC_PARAMS_CORE_DEFAULTS},
    [FC_SHARED_PARAM_SET_THESIS] = {.name = FC_SHARED_PARAM_SET_NAME_THESIS,
                                    FC_SHARED_VEHICLE_THESIS, FC_PARAMS_CORE_DEFAULTS},
};

const fc_params *fc_params_crazyflie2(void) { return &param_sets[FC_SHARED_PARAM_SET_CRAZYFLIE2]; }

const fc_params *fc_params_thesis(void) { return &param_sets[FC_SHARED_PARAM_SET_THESIS]; }

const fc_params *fc_params_by_name(const char *name) {
    for (int i = 0; name != 0 && i < FC_SHARED_PARAM_SET_COUNT; i++) {
        if (strcmp(param_sets[i].name, name) == 0) {
            return &param_sets[i];
        }
    }
    return 0;
}

static const char *const controller_names[] = FC_SHARED_CONTROLLER_NAMES;
static const char *const rotor_control_names[] = FC_SHARED_ROTOR_CONTROL_NAMES;

/* Index of name in names[0..n), -1 when absent (or name NULL). */
static int name_index(const char *const *names, int n, const char *name) {
    for (int i = 0; name != 0 && i < n; i++) {
        if (strcmp(names[i], name) == 0) {
            return i;
        }
    }
    return -1;
}

int fc_controller_parse(const char *name) {
    return name_index(controller_names, FC_SHARED_CONTROLLER_COUNT, name);
}

int fc_rotor_control_parse(const char *name) {
    return name_index(rotor_control_names, FC_SHARED_ROTOR_CONTROL_COUNT, name);
}

const char *fc_rotor_control_name(fc_rotor_control_kind kind) {
    return (unsigned)kind < FC_SHARED_ROTOR_CONTROL_COUNT ? rotor_control_names[kind] : "unknown";
}

const char *fc_controller_name(fc_controller_kind kind) {
    return (unsigned)kind < FC_SHARED_CONTROLLER_COUNT ? controller_names[kind] : "unknown";
}

/* Thesis erratum (5.3): Kw per deg/s in "thesis-5.3"; the values and the reasoning are
 * in firmware/shared/facts.toml ([[params.gain_sets]]), tests/model/test_margins.py. */
static const fc_gain_set gain_sets[] = FC_SHARED_GAIN_SETS;

int fc_params_apply_gains(fc_params *p, const char *name) {
    if (name == 0) {
        return -1;
    }
    for (unsigned k = 0; k < sizeof(gain_sets) / sizeof(gain_sets[0]); k++) {
        const fc_gain_set *g = &gain_sets[k];
        if (strcmp(g->name, name) == 0) {
            for (int i = 0; i < 3; i++) {
                p->se3_kp[i] = g->kp;
                p->se3_kv[i] = g->kv;
                p->se3_kr[i] = g->kr;
                p->se3_kw[i] = g->kw;
            }
            return 0;
        }
    }
    return -1;
}
