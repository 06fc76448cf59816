/* The flight core: wires the modules behind fc_core.h. */
#include "fc_core.h"

#include <math.h>
#include <string.h>

#include "fc_sat.h"

void fc_core_init(fc_core *c, const fc_params *params) {
    memset(c, 0, sizeof(*c));
    c->params = params;
    fc_traj_init(&c->traj);
    /* HOLD pieces are accepted through the filter the player uses */
    (void)fc_traj_set_smoothing(&c->traj, params->smooth_a, params->smooth_h);
    c->refusal.piece = -1;
    fc_commander_init(&c->commander, params);
    fc_vec3 zero = {0.0f, 0.0f, 0.0f};
    fc_ekf_init(&c->ekf, params, zero);
    fc_ekf_time_init(&c->est);
    fc_madgwick_init(&c->ahrs, params->madgwick_beta, params->madgwick_zeta);
    fc_se3_init(&c->se3);
    fc_attpid_init(&c->attpid, params, (float)params->tick_us * 1.0e-6f);
    fc_lqr_init(&c->lqr);
    fc_motors_zero(&c->motors);
    fc_rotor_ctrl_init(&c->rotor);
    c->state.q = fc_quat_identity();
    c->truth.q = fc_quat_identity();
    c->use_truth = params->estimator == FC_ESTIMATOR_PERFECT;
}

void fc_core_set_initial_position(fc_core *c, fc_vec3 pos) {
    c->ekf.p = pos;
    c->ekf.v = fc_vec3_make(0.0f, 0.0f, 0.0f);
    fc_ekf_reset_covariance(&c->ekf);
    c->ekf.resets--; /* not a fault */
    fc_ekf_time_reset_output(&c->est);
}

void fc_core_feed_imu(fc_core *c, uint64_t t_us, fc_vec3 gyro, fc_vec3 acc) {
    if (!isfinite(gyro.x) || !isfinite(gyro.y) || !isfinite(gyro.z) || !isfinite(acc.x) ||
        !isfinite(acc.y) || !isfinite(acc.z)) {
        return;
    }
    c->imu_gyro = gyro;
    c->imu_acc = acc;
    c->imu_t_us = t_us;
    c->imu_sum_gyro = fc_vec3_add(c->imu_sum_gyro, gyro);
    c->imu_sum_acc = fc_vec3_add(c->imu_sum_acc, acc);
    c->imu_fresh++;
}

/* Every measurement is queued with its sensor time and fused at that time by the
 * tick (fc_ekf_time.c). */
static int queue_meas(fc_core *c, fc_meas_kind kind, uint64_t t_us, const float *v, int n) {
    fc_meas m;
    memset(&m, 0, sizeof(m));
    m.kind = (uint8_t)kind;
    m.t_us = t_us;
    for (int i = 0; i < n && i < 8; i++) {
        m.v[i] = v[i];
    }
    return fc_ekf_time_push(&c->est, &m);
}

int fc_core_feed_mocap(fc_core *c, uint64_t t_us, fc_vec3 pos, float sigma) {
    const float v[4] = {pos.x, pos.y, pos.z, sigma > 0.0f ? sigma : c->params->mocap_sigma};
    return queue_meas(c, FC_MEAS_MOCAP, t_us, v, 4);
}

int fc_core_feed_uwb_toa(fc_core *c, uint64_t t_us, fc_vec3 anchor, float range, float sigma) {
    const float v[5] = {anchor.x, anchor.y, anchor.z, range, sigma > 0.0f ? sigma : c->params->uwb_sigma};
    return queue_meas(c, FC_MEAS_TOA, t_us, v, 5);
}

int fc_core_feed_uwb_tdoa(fc_core *c, uint64_t t_us, fc_vec3 anchor_a, fc_vec3 anchor_b, float d,
                          float sigma) {
    const float v[8] = {anchor_a.x, anchor_a.y, anchor_a.z, anchor_b.x, anchor_b.y, anchor_b.z, d,
                        sigma > 0.0f ? sigma : c->params->tdoa_sigma};
    return queue_meas(c, FC_MEAS_TDOA, t_us, v, 8);
}

int fc_core_feed_laser(fc_core *c, uint64_t t_us, float range) {
    return queue_meas(c, FC_MEAS_LASER, t_us, &range, 1);
}

int fc_core_feed_flow(fc_core *c, uint64_t t_us, float dx_px, float dy_px, float dt) {
    const float v[3] = {dx_px, dy_px, dt};
    return queue_meas(c, FC_MEAS_FLOW, t_us, v, 3);
}

int fc_core_feed_floor_target(fc_core *c, uint64_t t_us, float tx, float ty, float du, float dv) {
    const float v[4] = {tx, ty, du, dv};
    return queue_meas(c, FC_MEAS_TARGET, t_us, v, 4);
}

int fc_core_set_estimator(fc_core *c, uint32_t delay_us, fc_bias_source bias,
                          fc_attitude_source attitude, float gate_sigma) {
    if ((bias != FC_BIAS_NONE && bias != FC_BIAS_MADGWICK) ||
        (attitude != FC_ATTITUDE_EKF && attitude != FC_ATTITUDE_MADGWICK) || !isfinite(gate_sigma) ||
        fc_ekf_time_set_delay(&c->est, delay_us) != FC_OK) {
        return FC_ERR_INVALID;
    }
    c->est.bias = bias;
    c->est.attitude = attitude;
    c->ekf.gate_sigma = gate_sigma;
    return FC_OK;
}

void fc_core_estimator_status(const fc_core *c, fc_estimator_status *out) {
    memset(out, 0, sizeof(*out));
    uint64_t now = c->imu_t_us;
    for (int k = 0; k < FC_MEAS_KINDS; k++) {
        const fc_meas_stats *st = &c->est.stats[k];
        out->stats[k] = *st;
        if (st->accepted > 0) {
            out->used |= 1u << k;
            if (st->last_ok_us + FC_CORE_AID_TIMEOUT_US >= now) {
                out->live |= 1u << k;
            }
        }
    }
    out->aiding_lost = out->used != 0 && out->live == 0;
    out->failsafe_landings = c->aid_landings;
    out->covariance_resets = c->ekf.resets;
}

/* Aiding lost while flying (every sensor that was fused went silent or is refused):
 * the estimate is dead reckoning on the IMU, so land rather than drift on. */
static void aiding_failsafe(fc_core *c, uint64_t now_us) {
    fc_estimator_status st;
    fc_core_estimator_status(c, &st);
    if (!st.aiding_lost || !fc_commander_flying(&c->commander) ||
        c->commander.mode == FC_MODE_LANDING) {
        return;
    }
    uint64_t last = 0;
    for (int k = 0; k < FC_MEAS_KINDS; k++) {
        if (st.stats[k].last_ok_us > last) {
            last = st.stats[k].last_ok_us;
        }
    }
    if (last + FC_CORE_AID_LOST_LAND_US < c->imu_t_us && fc_core_land(c, now_us, 0.0f) == FC_OK) {
        c->aid_landings++;
    }
}

void fc_core_feed_rotor_speeds(fc_core *c, uint64_t t_us, const float omega[4],
                               const float current[4]) {
    (void)t_us;
    fc_rotor_ctrl_measure(&c->rotor, omega, current);
}

void fc_core_set_true_state(fc_core *c, const fc_state *truth) { c->truth = *truth; }

void fc_core_feed_battery(fc_core *c, uint64_t t_us, float volts) {
    (void)t_us;
    if (!isfinite(volts) || volts <= 0.0f) {
        return; /* no measurement */
    }
    c->battery_v = volts;
    if (volts < FC_CORE_LOW_BATTERY_V) {
        c->battery_low = 1;
    }
}

int fc_core_battery_low(const fc_core *c) { return c->battery_low; }

/* Low battery while in the air: land where it is (a takeoff in progress lands from
 * where it got to). Retried every tick until the commander accepts. */
static void battery_failsafe(fc_core *c, uint64_t now_us) {
    fc_mode m = c->commander.mode;
    if (!c->battery_low || (m != FC_MODE_TAKEOFF && m != FC_MODE_HOVER && m != FC_MODE_FOLLOW)) {
        return;
    }
    if (fc_core_land(c, now_us, 0.0f) == FC_OK) {
        c->battery_landings++;
    }
}

void fc_core_use_true_state(fc_core *c, int on) { c->use_truth = on != 0; }

static fc_vec3 current_position(const fc_core *c) {
    return c->use_truth ? c->truth.pos : c->ekf.p;
}

int fc_core_arm(fc_core *c, uint64_t now_us) {
    if (c->battery_low) {
        return FC_ERR_STATE;
    }
    return fc_commander_arm(&c->commander, &c->traj, current_position(c), now_us);
}

int fc_core_disarm(fc_core *c, uint64_t now_us) {
    int rc = fc_commander_disarm(&c->commander, now_us);
    if (rc == FC_OK) {
        fc_motors_zero(&c->motors);
    }
    return rc;
}

int fc_core_aided(const fc_core *c) {
    if (c->use_truth) {
        return 1;
    }
    fc_estimator_status st;
    fc_core_estimator_status(c, &st);
    return st.live != 0;
}

int fc_core_takeoff(fc_core *c, uint64_t now_us, float height, float duration) {
    /* Never leave the floor on the IMU alone: with no live aiding the estimate is dead
     * reckoning from the first instant (it drifts a metre in seconds). */
    if (!fc_core_aided(c) || c->battery_low) {
        return FC_ERR_STATE;
    }
    int rc = fc_commander_takeoff(&c->commander, current_position(c), height, duration, now_us);
    if (rc == FC_OK) {
        fc_se3_init(&c->se3);
        fc_attpid_reset(&c->attpid);
        fc_lqr_reset(&c->lqr);
    }
    return rc;
}

int fc_core_land(fc_core *c, uint64_t now_us, float duration) {
    return fc_commander_land(&c->commander, duration, now_us);
}

int fc_core_start_trajectory(fc_core *c, uint64_t now_us, uint64_t start_us, float scale) {
    memset(&c->commander.player.refusal, 0, sizeof(c->commander.player.refusal));
    c->commander.player.refusal.piece = -1;
    int rc = fc_commander_start(&c->commander, &c->traj, start_us, scale, now_us);
    if (rc == FC_ERR_INVALID) {
        c->refusal = c->commander.player.refusal;
    }
    return rc;
}

void fc_core_emergency_stop(fc_core *c, uint64_t now_us) {
    fc_commander_emergency(&c->commander, now_us);
    fc_motors_zero(&c->motors);
}

void fc_core_heartbeat(fc_core *c, uint64_t now_us) { fc_commander_heartbeat(&c->commander, now_us); }

int fc_core_write_pieces(fc_core *c, uint32_t offset, const fc_piece *pieces, uint32_t count) {
    return fc_traj_write(&c->traj, offset, pieces, count);
}

int fc_core_define_trajectory(fc_core *c, uint32_t offset, uint32_t count) {
    int rc = fc_traj_define(&c->traj, offset, count);
    if (rc != FC_OK) {
        c->refusal = c->traj.refusal;
    }
    return rc;
}

int fc_core_set_flight_volume(fc_core *c, fc_vec3 lo, fc_vec3 hi) {
    return fc_traj_set_volume(&c->traj, lo, hi);
}

int fc_core_set_trajectory_limits(fc_core *c, const fc_traj_limits *limits) {
    return fc_traj_set_limits(&c->traj, limits);
}

const fc_traj_limits *fc_core_trajectory_limits(const fc_core *c) { return &c->traj.limits; }

int fc_core_check_pieces(const fc_core *c, const fc_piece *pieces, uint32_t count, float scale,
                         fc_traj_refusal *why) {
    return fc_traj_check_pieces(&c->traj.limits, pieces, count, scale, 0, why);
}

const fc_traj_refusal *fc_core_trajectory_refusal(const fc_core *c) { return &c->refusal; }

uint32_t fc_core_setpoint_faults(const fc_core *c) {
    return fc_commander_setpoint_faults(&c->commander);
}

uint32_t fc_core_trajectory_capacity(void) { return FC_TRAJ_CAPACITY; }

void fc_core_tick(fc_core *c, uint64_t now_us) {
    const fc_params *p = c->params;
    c->now_us = now_us;
    c->ticks++;
    if (c->imu_fresh > 0) {
        float inv = 1.0f / (float)c->imu_fresh;
        fc_vec3 g = fc_vec3_scale(c->imu_sum_gyro, inv), a = fc_vec3_scale(c->imu_sum_acc, inv);
        fc_madgwick_update(&c->ahrs, g, a, c->imu_t_us);
        /* (6.14): the prediction integrates the bias-compensated rate when so set */
        fc_vec3 gp = c->est.bias == FC_BIAS_MADGWICK ? fc_vec3_sub(g, c->ahrs.bias) : g;
        fc_ekf_time_step(&c->est, &c->ekf, gp, a, c->imu_t_us);
        c->imu_sum_gyro = fc_vec3_make(0.0f, 0.0f, 0.0f);
        c->imu_sum_acc = fc_vec3_make(0.0f, 0.0f, 0.0f);
        c->imu_fresh = 0;
    }
    if (c->use_truth) {
        c->state = c->truth;
    } else {
        fc_ekf_time_output(&c->est, &c->ekf, &c->state);
        if (c->est.attitude == FC_ATTITUDE_MADGWICK) {
            c->state.q = c->ahrs.q;
        }
        c->state.omega = fc_vec3_sub(c->imu_gyro, c->ahrs.bias);
        aiding_failsafe(c, now_us);
    }
    battery_failsafe(c, now_us);
    fc_commander_update(&c->commander, &c->traj, c->state.pos, now_us);
    const float h = (float)p->tick_us * 1.0e-6f;
    if (!fc_commander_flying(&c->commander)) {
        fc_motors_zero(&c->motors);
        /* the rotor model spins down with the rotors */
        fc_rotor_ctrl_update(&c->rotor, p, c->motors.omega, c->motors.pwm, 0, h, c->motors.pwm);
        return;
    }
    const fc_setpoint *sp = &c->commander.sp;
    fc_flatness(p, sp, &c->flat);
    float thrust;
    fc_vec3 torque;
    if (p->controller == FC_CONTROLLER_PID) {
        fc_attpid_update(&c->attpid, p, &c->state, sp, &c->flat, &thrust, &torque);
    } else if (p->controller == FC_CONTROLLER_LQR || p->controller == FC_CONTROLLER_LQRI) {
        fc_lqr_update(&c->lqr, p, p->controller == FC_CONTROLLER_LQRI, &c->state, sp, &c->flat, h,
                      &thrust, &torque);
    } else {
        fc_se3_update(&c->se3, p, &c->state, sp, &c->flat, &thrust, &torque);
    }
    fc_vec3 zb = fc_quat_rotate(c->state.q, fc_vec3_make(0.0f, 0.0f, 1.0f));
    thrust = fc_sat_thrust(p, thrust, zb); /* S_T, (5.3) */
    torque = fc_sat_torque(p, torque);     /* S_tau */
    fc_power_distribute(p, thrust, torque, &c->motors); /* (4.1), S_Omega */
    fc_rotor_ctrl_update(&c->rotor, p, c->motors.omega, c->motors.pwm, 1, h, c->motors.pwm);
}

const fc_motors *fc_core_motors(const fc_core *c) { return &c->motors; }

void fc_core_estimate(const fc_core *c, fc_estimate *out) {
    float var[FC_EKF_DIM];
    fc_ekf_variances(&c->ekf, var);
    out->t_us = c->use_truth ? c->now_us : c->ekf.t_us;
    if (c->use_truth) {
        out->pos = c->truth.pos;
        out->vel = c->truth.vel;
        out->q = c->truth.q;
        out->omega = c->truth.omega;
    } else { /* the output: the filter at its horizon carried to the newest IMU time */
        fc_state s;
        fc_ekf_time_output(&c->est, &c->ekf, &s);
        out->t_us = c->est.out_valid ? c->est.out_t_us : c->ekf.t_us;
        out->pos = s.pos;
        out->vel = s.vel;
        out->q = c->est.attitude == FC_ATTITUDE_MADGWICK ? c->ahrs.q : s.q;
        out->omega = fc_vec3_sub(c->imu_gyro, c->ahrs.bias);
    }
    for (int i = 0; i < 3; i++) {
        out->pos_var[i] = c->use_truth ? 0.0f : var[FC_EKF_P + i];
        out->vel_var[i] = c->use_truth ? 0.0f : var[FC_EKF_V + i];
        out->att_var[i] = c->use_truth ? 0.0f : var[FC_EKF_E + i];
    }
}

const fc_setpoint *fc_core_setpoint(const fc_core *c) { return &c->commander.sp; }

fc_mode fc_core_mode(const fc_core *c) { return c->commander.mode; }

const char *fc_mode_name(fc_mode m) {
    switch (m) {
    case FC_MODE_IDLE: return "idle";
    case FC_MODE_ARMED: return "armed";
    case FC_MODE_TAKEOFF: return "takeoff";
    case FC_MODE_HOVER: return "hover";
    case FC_MODE_FOLLOW: return "follow";
    case FC_MODE_LANDING: return "landing";
    case FC_MODE_EMERGENCY: return "emergency";
    }
    return "unknown";
}
