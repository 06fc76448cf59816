/* What the SITL sends and when: estimate, truth and setpoint (ODOMETRY,
 * POSITION_TARGET_LOCAL_NED) at --telemetry-hz, attitude and local position every
 * SLOW_TELEMETRY_DIVISOR of those, the status set (ESTIMATOR_STATUS, SYS_STATUS,
 * BATTERY_STATUS, HOME_POSITION, EXTENDED_SYS_STATE) at 5 Hz, the rotor estimate,
 * the HEARTBEAT, and the frames standard clients ask for. */
#define _GNU_SOURCE
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "sitl_frames.h"
#include "sitl_link.h"
#include "sitl_telemetry.h"

/* Telemetry periods in 1 ms ticks: SYS_STATUS/BATTERY_STATUS at 5 Hz (the rotor
 * estimate halfway between two), the HEARTBEAT at 2 Hz besides one on every mode
 * change; attitude and the slow set every SLOW_TELEMETRY_DIVISOR fast frames. */
#define STATUS_PERIOD_TICKS 200u
#define HEARTBEAT_PERIOD_TICKS 500u
#define SLOW_TELEMETRY_DIVISOR 5u

void sitl_send_heartbeat(sitl *s) {
    mavlink_message_t m;
    fc_mode mode = fc_core_mode(&s->core);
    mavlink_heartbeat_t hb;
    memset(&hb, 0, sizeof(hb));
    hb.type = MAV_TYPE_QUADROTOR;
    hb.autopilot = MAV_AUTOPILOT_GENERIC;
    hb.base_mode = MAV_MODE_FLAG_CUSTOM_MODE_ENABLED;
    if (mode != FC_MODE_IDLE && mode != FC_MODE_EMERGENCY) hb.base_mode |= MAV_MODE_FLAG_SAFETY_ARMED;
    /* custom_mode: fc_mode, link-loss failsafe stage, landed (layout: facts.toml) */
    hb.custom_mode = (uint32_t)mode |
                     ((uint32_t)s->core.commander.link_lost << FC_SHARED_CUSTOM_MODE_LINK_LOST_SHIFT) |
                     ((uint32_t)(s->body.landed ? 1 : 0) << FC_SHARED_CUSTOM_MODE_LANDED_SHIFT);
    hb.system_status = mode == FC_MODE_EMERGENCY ? MAV_STATE_EMERGENCY
                       : (mode == FC_MODE_IDLE || mode == FC_MODE_ARMED) ? MAV_STATE_STANDBY
                                                                          : MAV_STATE_ACTIVE;
    if (s->core.commander.link_lost) hb.system_status = MAV_STATE_CRITICAL;
    mavlink_msg_heartbeat_encode_chan((uint8_t)s->o.id, COMP_AUTOPILOT, MAVLINK_COMM_0, &m, &hb);
    sitl_send_msg(s, &m);
}

static void fill_cov(float cov[21], const float var[3], const float att[3]) {
    /* upper triangle of 6x6 row-major: diagonal at 0, 6, 11, 15, 18, 20 */
    static const int diag[6] = {0, 6, 11, 15, 18, 20};
    for (int i = 0; i < 21; i++) cov[i] = 0.0f;
    /* ENU -> NED swaps the x and y variances; body FLU -> FRD keeps them */
    cov[diag[0]] = var[1];
    cov[diag[1]] = var[0];
    cov[diag[2]] = var[2];
    for (int i = 0; i < 3; i++) cov[diag[3 + i]] = att ? att[i] : NAN;
}

static void send_odometry(sitl *s, uint8_t comp, uint64_t t_us, const float pos[3],
                          const float vel[3], const float q[4], const float omega[3],
                          const float pos_var[3], const float vel_var[3],
                          const float att_var[3], uint8_t est_type) {
    mavlink_message_t m;
    mavlink_odometry_t od;
    memset(&od, 0, sizeof(od));
    float t[3];
    od.time_usec = t_us;
    sitl_enu_to_ned(pos, t);
    od.x = t[0];
    od.y = t[1];
    od.z = t[2];
    sitl_quat_enu_flu_to_ned_frd(q, od.q);
    sitl_enu_to_ned(vel, t);
    od.vx = t[0];
    od.vy = t[1];
    od.vz = t[2];
    sitl_flu_to_frd(omega, t);
    od.rollspeed = t[0];
    od.pitchspeed = t[1];
    od.yawspeed = t[2];
    fill_cov(od.pose_covariance, pos_var, att_var);
    fill_cov(od.velocity_covariance, vel_var, 0);
    od.frame_id = MAV_FRAME_LOCAL_NED;
    od.child_frame_id = MAV_FRAME_LOCAL_NED; /* twist: linear velocity in NED */
    od.estimator_type = est_type;
    od.reset_counter = (uint8_t)s->core.ekf.resets;
    od.quality = 100;
    mavlink_msg_odometry_encode_chan((uint8_t)s->o.id, comp, MAVLINK_COMM_0, &m, &od);
    sitl_send_msg(s, &m);
}

static void v3(const fc_vec3 v, float o[3]) {
    o[0] = v.x;
    o[1] = v.y;
    o[2] = v.z;
}

static void send_fast_telemetry(sitl *s) {
    uint64_t t = sitl_vehicle_us(s);
    fc_estimate e;
    fc_core_estimate(&s->core, &e);
    float pos[3], vel[3], q[4] = {e.q.w, e.q.x, e.q.y, e.q.z}, om[3];
    v3(e.pos, pos);
    v3(e.vel, vel);
    v3(e.omega, om);
    send_odometry(s, COMP_AUTOPILOT, t, pos, vel, q, om, e.pos_var, e.vel_var, e.att_var,
                  MAV_ESTIMATOR_TYPE_AUTOPILOT);
    /* truth from the simulator component */
    const double *x = s->body.x;
    float tp[3], tv[3], tq[4], tw[3];
    for (int i = 0; i < 3; i++) {
        tp[i] = (float)x[SITL_P + i];
        tv[i] = (float)x[SITL_V + i];
        tw[i] = (float)x[SITL_W + i];
    }
    for (int i = 0; i < 4; i++) tq[i] = (float)x[SITL_Q + i];
    const float zero[3] = {0.0f, 0.0f, 0.0f};
    send_odometry(s, COMP_TRUTH, t, tp, tv, tq, tw, zero, zero, zero, MAV_ESTIMATOR_TYPE_UNKNOWN);
    /* setpoint */
    const fc_setpoint *sp = fc_core_setpoint(&s->core);
    mavlink_message_t m;
    mavlink_position_target_local_ned_t pt;
    memset(&pt, 0, sizeof(pt));
    float a[3], b[3];
    pt.time_boot_ms = (uint32_t)(t / 1000u);
    v3(sp->pos, a);
    sitl_enu_to_ned(a, b);
    pt.x = b[0]; pt.y = b[1]; pt.z = b[2];
    v3(sp->vel, a);
    sitl_enu_to_ned(a, b);
    pt.vx = b[0]; pt.vy = b[1]; pt.vz = b[2];
    v3(sp->acc, a);
    sitl_enu_to_ned(a, b);
    pt.afx = b[0]; pt.afy = b[1]; pt.afz = b[2];
    pt.yaw = sitl_yaw_enu_to_ned(sp->yaw);
    pt.yaw_rate = -sp->yaw_rate;
    pt.type_mask = 0;
    pt.coordinate_frame = MAV_FRAME_LOCAL_NED;
    mavlink_msg_position_target_local_ned_encode_chan((uint8_t)s->o.id, COMP_AUTOPILOT,
                                                      MAVLINK_COMM_0, &m, &pt);
    sitl_send_msg(s, &m);
}

static void send_slow_telemetry(sitl *s) {
    uint64_t t = sitl_vehicle_us(s);
    fc_estimate e;
    fc_core_estimate(&s->core, &e);
    mavlink_message_t m;
    float a[3], b[3], q[4] = {e.q.w, e.q.x, e.q.y, e.q.z};
    mavlink_attitude_quaternion_t aq;
    memset(&aq, 0, sizeof(aq));
    aq.time_boot_ms = (uint32_t)(t / 1000u);
    float qn[4];
    sitl_quat_enu_flu_to_ned_frd(q, qn);
    aq.q1 = qn[0]; aq.q2 = qn[1]; aq.q3 = qn[2]; aq.q4 = qn[3];
    v3(e.omega, a);
    sitl_flu_to_frd(a, b);
    aq.rollspeed = b[0]; aq.pitchspeed = b[1]; aq.yawspeed = b[2];
    mavlink_msg_attitude_quaternion_encode_chan((uint8_t)s->o.id, COMP_AUTOPILOT, MAVLINK_COMM_0, &m, &aq);
    sitl_send_msg(s, &m);
    mavlink_local_position_ned_t lp;
    memset(&lp, 0, sizeof(lp));
    lp.time_boot_ms = aq.time_boot_ms;
    v3(e.pos, a);
    sitl_enu_to_ned(a, b);
    lp.x = b[0]; lp.y = b[1]; lp.z = b[2];
    v3(e.vel, a);
    sitl_enu_to_ned(a, b);
    lp.vx = b[0]; lp.vy = b[1]; lp.vz = b[2];
    mavlink_msg_local_position_ned_encode_chan((uint8_t)s->o.id, COMP_AUTOPILOT, MAVLINK_COMM_0, &m, &lp);
    sitl_send_msg(s, &m);
}

/* ESTIMATOR_STATUS flags from the live sensor kinds (fc_core_estimator_status):
 * absolute horizontal position from mocap, UWB or the floor target, relative from flow;
 * vertical from mocap/UWB (absolute) or the laser (above ground); CONST_POS_MODE when
 * every fused sensor went silent (the core then lands); GPS_GLITCH (the only "aiding
 * glitch" flag MAVLink has) when the innovation gate refused a measurement since the
 * last status, with pos_horiz_ratio the refused fraction. Perfect sensors: all set. */
static uint16_t estimator_flags(sitl *s, mavlink_estimator_status_t *es) {
    if (s->sens.set == SITL_SENSORS_PERFECT) {
        return ESTIMATOR_ATTITUDE | ESTIMATOR_VELOCITY_HORIZ | ESTIMATOR_VELOCITY_VERT |
               ESTIMATOR_POS_HORIZ_REL | ESTIMATOR_POS_HORIZ_ABS | ESTIMATOR_POS_VERT_ABS;
    }
    fc_estimator_status st;
    fc_core_estimator_status(&s->core, &st);
    const uint32_t absolute = (1u << FC_MEAS_MOCAP) | (1u << FC_MEAS_TOA) | (1u << FC_MEAS_TDOA);
    uint16_t f = ESTIMATOR_ATTITUDE;
    if (st.live & (absolute | (1u << FC_MEAS_FLOW) | (1u << FC_MEAS_TARGET))) f |= ESTIMATOR_VELOCITY_HORIZ | ESTIMATOR_POS_HORIZ_REL;
    if (st.live & (absolute | (1u << FC_MEAS_TARGET))) f |= ESTIMATOR_POS_HORIZ_ABS;
    if (st.live & absolute) f |= ESTIMATOR_POS_VERT_ABS | ESTIMATOR_VELOCITY_VERT;
    if (st.live & (1u << FC_MEAS_LASER)) f |= ESTIMATOR_POS_VERT_AGL | ESTIMATOR_VELOCITY_VERT;
    if (st.aiding_lost) f |= ESTIMATOR_CONST_POS_MODE;
    uint32_t gated = 0, seen = 0;
    for (int k = 0; k < FC_MEAS_KINDS; k++) {
        gated += st.stats[k].gated;
        seen += st.stats[k].gated + st.stats[k].accepted;
    }
    if (gated > s->status_gated) f |= ESTIMATOR_GPS_GLITCH;
    es->pos_horiz_ratio = seen ? (float)gated / (float)seen : 0.0f;
    s->status_gated = gated;
    return f;
}

/* The estimator's counters as NAMED_VALUE_FLOAT (totals since boot; the gcs dialect
 * has no NAMED_VALUE_INT): est_acc, est_gate,
 * est_late, est_drop, est_bad over all kinds, and est_land (failsafe landings). */
static void send_estimator_counts(sitl *s) {
    if (s->sens.set == SITL_SENSORS_PERFECT) return;
    fc_estimator_status st;
    fc_core_estimator_status(&s->core, &st);
    int32_t v[6] = {0, 0, 0, 0, 0, (int32_t)st.failsafe_landings};
    for (int k = 0; k < FC_MEAS_KINDS; k++) {
        v[0] += (int32_t)st.stats[k].accepted;
        v[1] += (int32_t)st.stats[k].gated;
        v[2] += (int32_t)st.stats[k].late;
        v[3] += (int32_t)st.stats[k].dropped;
        v[4] += (int32_t)st.stats[k].invalid;
    }
    /* char[10]: MAVLink copies all 10 bytes of a name (a shorter literal would be read past its end) */
    static const char names[6][10] = {"est_acc", "est_gate", "est_late", "est_drop", "est_bad", "est_land"};
    uint32_t ms = (uint32_t)(sitl_vehicle_us(s) / 1000u);
    for (int i = 0; i < 6; i++) {
        mavlink_message_t m;
        mavlink_msg_named_value_float_pack_chan((uint8_t)s->o.id, COMP_AUTOPILOT, MAVLINK_COMM_0, &m, ms,
                                                names[i], (float)v[i]);
        sitl_send_msg(s, &m);
    }
}

/* ---- what standard MAVLink clients (MAVSDK, QGroundControl) read ---- */

/* SYS_STATUS sensor bits: the IMU (gyro, accel), the position sensors of the sensor set,
 * the control loops, motors, AHRS, battery and the pre-arm check, as present/enabled/
 * healthy. The position sensors are healthy while the estimator is aided (fc_core_aided);
 * UWB has no MAVLink sensor bit and is reported through AHRS and the pre-arm check only. */
static uint32_t position_sensor_bits(const sitl *s) {
    switch (s->sens.set) {
    case SITL_SENSORS_PERFECT: return MAV_SYS_STATUS_SENSOR_EXTERNAL_GROUND_TRUTH;
    case SITL_SENSORS_MOCAP: case SITL_SENSORS_MOCAP_CAMERAS: return MAV_SYS_STATUS_SENSOR_VISION_POSITION;
    case SITL_SENSORS_FLOW_LASER: case SITL_SENSORS_FLOW_LASER_UWB:
        return MAV_SYS_STATUS_SENSOR_OPTICAL_FLOW | MAV_SYS_STATUS_SENSOR_LASER_POSITION;
    default: return 0;
    }
}

static void fill_sensor_bits(const sitl *s, mavlink_sys_status_t *ss, int battery_ok) {
    const uint32_t imu = MAV_SYS_STATUS_SENSOR_3D_GYRO | MAV_SYS_STATUS_SENSOR_3D_ACCEL;
    const uint32_t loops = MAV_SYS_STATUS_SENSOR_ANGULAR_RATE_CONTROL | MAV_SYS_STATUS_SENSOR_ATTITUDE_STABILIZATION |
                           MAV_SYS_STATUS_SENSOR_YAW_POSITION | MAV_SYS_STATUS_SENSOR_Z_ALTITUDE_CONTROL |
                           MAV_SYS_STATUS_SENSOR_XY_POSITION_CONTROL;
    const uint32_t pos = position_sensor_bits(s);
    const fc_mode mode = fc_core_mode(&s->core);
    const int armed = mode != FC_MODE_IDLE && mode != FC_MODE_EMERGENCY;
    const int aided = fc_core_aided(&s->core);
    const int prearm = aided && battery_ok && !s->core.commander.link_lost && mode != FC_MODE_EMERGENCY;
    ss->onboard_control_sensors_present = imu | pos | loops | MAV_SYS_STATUS_SENSOR_MOTOR_OUTPUTS |
                                          MAV_SYS_STATUS_AHRS | MAV_SYS_STATUS_SENSOR_BATTERY |
                                          MAV_SYS_STATUS_PREARM_CHECK;
    ss->onboard_control_sensors_enabled = imu | pos | MAV_SYS_STATUS_AHRS | MAV_SYS_STATUS_SENSOR_BATTERY |
                                          MAV_SYS_STATUS_PREARM_CHECK |
                                          (armed ? loops | MAV_SYS_STATUS_SENSOR_MOTOR_OUTPUTS : 0u);
    ss->onboard_control_sensors_health = imu | loops | MAV_SYS_STATUS_SENSOR_MOTOR_OUTPUTS |
                                         (aided ? pos | MAV_SYS_STATUS_AHRS : 0u) |
                                         (battery_ok ? MAV_SYS_STATUS_SENSOR_BATTERY : 0u) |
                                         (prearm ? MAV_SYS_STATUS_PREARM_CHECK : 0u);
}

/* HOME_POSITION: where the vehicle booted, in the local frame (NED). There is no
 * global frame indoors: latitude, longitude and altitude are 0. */
void sitl_send_home(sitl *s) {
    mavlink_home_position_t h;
    memset(&h, 0, sizeof(h));
    const float enu[3] = {(float)s->o.home[0], (float)s->o.home[1], (float)s->o.home[2]};
    float ned[3];
    sitl_enu_to_ned(enu, ned);
    h.x = ned[0];
    h.y = ned[1];
    h.z = ned[2];
    h.q[0] = 1.0f;
    h.time_usec = sitl_vehicle_us(s);
    mavlink_message_t m;
    mavlink_msg_home_position_encode_chan((uint8_t)s->o.id, COMP_AUTOPILOT, MAVLINK_COMM_0, &m, &h);
    sitl_send_msg(s, &m);
}

/* EXTENDED_SYS_STATE: a multicopter, and its landed state from the core's mode. */
void sitl_send_extended_state(sitl *s) {
    mavlink_extended_sys_state_t e;
    memset(&e, 0, sizeof(e));
    e.vtol_state = MAV_VTOL_STATE_MC;
    switch (fc_core_mode(&s->core)) {
    case FC_MODE_TAKEOFF: e.landed_state = MAV_LANDED_STATE_TAKEOFF; break;
    case FC_MODE_HOVER: case FC_MODE_FOLLOW: e.landed_state = MAV_LANDED_STATE_IN_AIR; break;
    case FC_MODE_LANDING: e.landed_state = MAV_LANDED_STATE_LANDING; break;
    default: e.landed_state = s->body.landed ? MAV_LANDED_STATE_ON_GROUND : MAV_LANDED_STATE_IN_AIR; break;
    }
    mavlink_message_t m;
    mavlink_msg_extended_sys_state_encode_chan((uint8_t)s->o.id, COMP_AUTOPILOT, MAVLINK_COMM_0, &m, &e);
    sitl_send_msg(s, &m);
}

/* AUTOPILOT_VERSION, on request: MAVLink 2; flight_custom_version "sitl-mav" (what
 * the Fleet tab shows: gcs/ui/fleet_panel.py KINDS); uid the vehicle id. */
void sitl_send_autopilot_version(sitl *s) {
    mavlink_autopilot_version_t v;
    memset(&v, 0, sizeof(v));
    v.capabilities = MAV_PROTOCOL_CAPABILITY_MAVLINK2 | MAV_PROTOCOL_CAPABILITY_PARAM_FLOAT;
    memcpy(v.flight_custom_version, "sitl-mav", 8);
    v.uid = (uint64_t)s->o.id;
    mavlink_message_t m;
    mavlink_msg_autopilot_version_encode_chan((uint8_t)s->o.id, COMP_AUTOPILOT, MAVLINK_COMM_0, &m, &v);
    sitl_send_msg(s, &m);
}

/* The one parameter: TRAJ_CAPACITY, the pieces the trajectory memory holds (read-only;
 * the ground asks before an upload, as it asks a CRTP vehicle through its bridge). */
void sitl_send_capacity_param(sitl *s) {
    char id[16] = FC_SHARED_CAPACITY_PARAM;
    mavlink_message_t m;
    mavlink_msg_param_value_pack_chan((uint8_t)s->o.id, COMP_AUTOPILOT, MAVLINK_COMM_0, &m, id,
                                      (float)FC_TRAJ_CAPACITY, MAV_PARAM_TYPE_REAL32, 1, 0);
    sitl_send_msg(s, &m);
}

static void send_status(sitl *s) {
    mavlink_message_t m;
    fc_estimate e;
    fc_core_estimate(&s->core, &e);
    mavlink_estimator_status_t es;
    memset(&es, 0, sizeof(es));
    es.time_usec = sitl_vehicle_us(s);
    es.pos_horiz_accuracy = sqrtf(e.pos_var[0] + e.pos_var[1]);
    es.pos_vert_accuracy = sqrtf(e.pos_var[2]);
    es.flags = estimator_flags(s, &es);
    mavlink_msg_estimator_status_encode_chan((uint8_t)s->o.id, COMP_AUTOPILOT, MAVLINK_COMM_0, &m, &es);
    sitl_send_msg(s, &m);
    send_estimator_counts(s);
    double frac = sitl_battery_fraction(&s->battery);
    uint16_t mv = (uint16_t)sitl_battery_mv(&s->battery);
    mavlink_sys_status_t ss;
    memset(&ss, 0, sizeof(ss));
    ss.voltage_battery = mv;
    ss.current_battery = -1;
    ss.battery_remaining = (int8_t)(100.0 * frac);
    ss.drop_rate_comm = 0;
    ss.errors_comm = (uint16_t)(s->frames_bad > 65535u ? 65535u : s->frames_bad);
    fill_sensor_bits(s, &ss, !fc_core_battery_low(&s->core));
    mavlink_msg_sys_status_encode_chan((uint8_t)s->o.id, COMP_AUTOPILOT, MAVLINK_COMM_0, &m, &ss);
    sitl_send_msg(s, &m);
    mavlink_battery_status_t bs;
    memset(&bs, 0, sizeof(bs));
    bs.voltages[0] = mv;
    for (int i = 1; i < 10; i++) bs.voltages[i] = UINT16_MAX;
    bs.current_battery = -1;
    bs.current_consumed = -1;
    bs.energy_consumed = (int32_t)(s->battery.energy_j / 100.0);
    bs.temperature = INT16_MAX;
    bs.battery_remaining = ss.battery_remaining;
    bs.type = MAV_BATTERY_TYPE_LIPO;
    mavlink_msg_battery_status_encode_chan((uint8_t)s->o.id, COMP_AUTOPILOT, MAVLINK_COMM_0, &m, &bs);
    sitl_send_msg(s, &m);
    sitl_send_home(s);
    sitl_send_extended_state(s);
}

/* The rotor 1 estimate of H_{U->I} (4.8)-(4.13) as NAMED_VALUE_FLOAT rls_a1, rls_a0,
 * rls_b1, rls_b0 and rls_tr (trace of P). */
static void send_rotor_estimate(sitl *s) {
    const fc_rls *r = &s->core.rotor.rls[0];
    if (r->samples < 2) return;
    static const char names[5][10] = {"rls_a1", "rls_a0", "rls_b1", "rls_b0", "rls_tr"}; /* MAVLink reads 10 */
    uint32_t ms = (uint32_t)(sitl_vehicle_us(s) / 1000u);
    for (int i = 0; i < 5; i++) {
        mavlink_message_t m;
        float v = i < 4 ? r->theta[i] : fc_rls_trace(r);
        mavlink_msg_named_value_float_pack_chan((uint8_t)s->o.id, COMP_AUTOPILOT, MAVLINK_COMM_0,
                                                &m, ms, names[i], v);
        sitl_send_msg(s, &m);
    }
}


/* The core's low-battery latch, once: it lands (when in the air) and refuses ARM and
 * TAKEOFF from now on (fc_core.h FC_CORE_LOW_BATTERY_V). */
static void report_battery(sitl *s) {
    if (s->battery_reported || !fc_core_battery_low(&s->core)) return;
    s->battery_reported = 1;
    char text[50];
    snprintf(text, sizeof(text), "low battery: %s (%.2f V, %d%%)",
             s->core.battery_landings > 0 ? "landing" : "arming refused", (double)s->core.battery_v,
             (int)(100.0 * sitl_battery_fraction(&s->battery)));
    sitl_statustext(s, MAV_SEVERITY_WARNING, text);
}

/* The commander held its last good setpoint instead of a non-finite one: say so. */
static void report_setpoint_faults(sitl *s) {
    uint32_t n = fc_core_setpoint_faults(&s->core);
    if (n == s->setpoint_faults) return;
    s->setpoint_faults = n;
    char text[50];
    snprintf(text, sizeof(text), "setpoint not finite: holding last good (%u)", (unsigned)n);
    sitl_statustext(s, MAV_SEVERITY_CRITICAL, text);
}

/* The core landed because every position aid went silent (fc_core.c aiding_failsafe):
 * say so, as the low-battery landing does, so a landing nobody asked for has a reason. */
static void report_aid_landing(sitl *s) {
    if (s->core.aid_landings == s->aid_landings_reported) return;
    s->aid_landings_reported = s->core.aid_landings;
    sitl_statustext(s, MAV_SEVERITY_CRITICAL, "position aiding lost: landing");
    printf("AIDING_LOST t_us=%llu\n", (unsigned long long)sitl_vehicle_us(s));
    fflush(stdout);
}

/* A mode change: heartbeat, STATUSTEXT and a console line (for tests that cut the link),
 * whether it happened in a tick or on a command. */
void sitl_report_mode(sitl *s) {
    fc_mode mode = fc_core_mode(&s->core);
    if (mode == s->last_mode) return;
    sitl_send_heartbeat(s);
    char text[50];
    snprintf(text, sizeof(text), "mode %s", fc_mode_name(mode));
    sitl_statustext(s, MAV_SEVERITY_INFO, text);
    printf("MODE %s t_us=%llu link_lost=%d z=%.4f landed=%d\n", fc_mode_name(mode),
           (unsigned long long)sitl_vehicle_us(s), s->core.commander.link_lost, s->body.x[SITL_P + 2],
           s->body.landed);
    fflush(stdout);
    s->last_mode = mode;
}

/* Everything due at this tick (lock-step and wall clock alike): telemetry at
 * --telemetry-hz, the status set, the heartbeat, mode changes; then the datagram and
 * the CRTP service. */
void sitl_telemetry_tick(sitl *s) {
    const uint64_t t = sitl_vehicle_us(s);
    uint64_t k = s->sim_us / 1000u;
    uint64_t fast = (uint64_t)(1000.0 / s->o.telemetry_hz + 0.5);
    if (fast < 1) fast = 1;
    fc_mode mode = fc_core_mode(&s->core);
    if (k % fast == 0) send_fast_telemetry(s);
    if (k % (fast * SLOW_TELEMETRY_DIVISOR) == 0) send_slow_telemetry(s);
    if (k % STATUS_PERIOD_TICKS == 0) send_status(s);
    if (k % STATUS_PERIOD_TICKS == STATUS_PERIOD_TICKS / 2) send_rotor_estimate(s); /* between two */
    if (k % HEARTBEAT_PERIOD_TICKS == 0 && mode == s->last_mode) sitl_send_heartbeat(s);
    report_battery(s);
    report_aid_landing(s);
    sitl_report_mode(s);
    report_setpoint_faults(s);
    sitl_flush_out(s);
    if (s->crtp.fd >= 0) { /* the battery as send_status reports it */
        float vbat = (float)(sitl_battery_mv(&s->battery) * 1e-3);
        sitl_crtp_service(&s->crtp, t, vbat, (uint8_t)s->sens.set);
    }
}


