/* COMMAND_LONG: dispatch, the dedupe of retries and duplicated frames, the range
 * checks of float parameters that stand for integers, and the answers (COMMAND_ACK,
 * a STATUSTEXT with the reason of a denial). */
#define _GNU_SOURCE
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "sitl_commands.h"
#include "sitl_link.h"
#include "sitl_telemetry.h"

static void command_ack(sitl *s, const mavlink_message_t *rx, uint16_t cmd, uint8_t result) {
    mavlink_message_t m;
    mavlink_command_ack_t a;
    memset(&a, 0, sizeof(a));
    a.command = cmd;
    a.result = result;
    a.target_system = rx->sysid;
    a.target_component = rx->compid;
    s->last_cmd.result = result;
    mavlink_msg_command_ack_encode_chan((uint8_t)s->o.id, COMP_AUTOPILOT, MAVLINK_COMM_0, &m, &a);
    sitl_send_msg(s, &m);
}

static uint8_t result_of(int rc) {
    if (rc == FC_OK) return MAV_RESULT_ACCEPTED;
    if (rc == FC_ERR_STATE) return MAV_RESULT_TEMPORARILY_REJECTED;
    return MAV_RESULT_DENIED;
}

/* Why the trajectory check refused, in one STATUSTEXT (50 characters): the rule, the
 * piece, the value against the limit, the played time and the scale. */
void sitl_report_refusal(sitl *s, const char *what, const fc_traj_refusal *r) {
    char text[64];
    snprintf(text, sizeof(text), "%s: %s p%d %.3g>%.3g t=%.2f x%.3g", what, fc_traj_rule_name(r->rule),
             (int)r->piece, (double)r->value, (double)r->limit, (double)r->t, (double)r->scale);
    text[49] = 0;
    sitl_statustext(s, MAV_SEVERITY_WARNING, text);
}

/* A float command parameter as a whole number in [0, max]; 0 when it is not one (NaN,
 * infinite, negative, fractional or too large): converting those would be undefined
 * behaviour (C11 6.3.1.4). */
static int param_whole(float v, double max, uint64_t *out) {
    double d = (double)v;
    if (!isfinite(d) || d < 0.0 || d > max || floor(d) != d) return 0;
    *out = (uint64_t)d;
    return 1;
}

/* Denies a command with a reason the operator can read. */
static void deny(sitl *s, const mavlink_message_t *rx, uint16_t cmd, const char *why) {
    command_ack(s, rx, cmd, MAV_RESULT_DENIED);
    sitl_statustext(s, MAV_SEVERITY_WARNING, why);
}

/* The largest takeoff height accepted (m): well above any indoor room. */
#define TAKEOFF_MAX_HEIGHT_M 10.0f
/* The takeoff height when a client leaves it to the vehicle (param7 NaN) (m). */
#define TAKEOFF_DEFAULT_HEIGHT_M 1.0f

static void start_trajectory(sitl *s, const mavlink_message_t *rx, const mavlink_command_long_t *c) {
    uint64_t upload = 0, sec = 0, usec = 0;
    if (!param_whole(c->param4, 65535.0, &upload)) {
        deny(s, rx, c->command, "start: param4 (upload id) not in 0..65535");
        return;
    }
    if (!sitl_upload_startable(&s->upload, (uint16_t)upload)) {
        deny(s, rx, c->command, "start: that upload is not the committed one");
        return;
    }
    /* float32 holds every whole second below 2^24 exactly (the ground splits there) */
    if (!param_whole(c->param1, 16777215.0, &sec) || !param_whole(c->param2, 999999.0, &usec)) {
        deny(s, rx, c->command, "start: time not whole s in 0..2^24-1 and us in 0..999999");
        return;
    }
    float scale = c->param3 == 0.0f ? 1.0f : c->param3;
    if (!isfinite(scale) || !(scale > 0.0f)) {
        deny(s, rx, c->command, "start: time scale not finite and > 0");
        return;
    }
    uint64_t start = sec * 1000000ull + usec;
    if (start < sitl_vehicle_us(s)) { /* a late START would jump into the middle of the trajectory */
        deny(s, rx, c->command, "start: time already past");
        return;
    }
    int rc = fc_core_start_trajectory(&s->core, sitl_vehicle_us(s), start, scale);
    command_ack(s, rx, c->command, result_of(rc));
    if (rc == FC_OK) {
        char text[50];
        snprintf(text, sizeof(text), "start_us=%llu", (unsigned long long)start);
        sitl_statustext(s, MAV_SEVERITY_INFO, text);
    } else if (rc == FC_ERR_INVALID) {
        sitl_report_refusal(s, "start refused", fc_core_trajectory_refusal(&s->core));
    }
}

/* Whether c repeats the last command (a retry after a lost ACK, or the link's
 * duplicate of its frame); remembers c if not. */
static int is_retry(sitl *s, const mavlink_message_t *rx, const mavlink_command_long_t *c) {
    const float p[7] = {c->param1, c->param2, c->param3, c->param4, c->param5, c->param6, c->param7};
    int same = s->last_cmd.valid && s->last_cmd.sysid == rx->sysid && s->last_cmd.command == c->command &&
               memcmp(s->last_cmd.param, p, sizeof(p)) == 0;
    if (same && (c->confirmation > 0 || rx->seq == s->last_cmd.seq)) return 1;
    s->last_cmd.valid = 1;
    s->last_cmd.sysid = rx->sysid;
    s->last_cmd.seq = rx->seq;
    s->last_cmd.command = c->command;
    memcpy(s->last_cmd.param, p, sizeof(p));
    return 0;
}

void sitl_handle_command(sitl *s, const mavlink_message_t *rx) {
    mavlink_command_long_t c;
    mavlink_msg_command_long_decode(rx, &c);
    if (c.target_system != s->o.id && c.target_system != 0) return;
    if (is_retry(s, rx, &c)) {
        command_ack(s, rx, c.command, s->last_cmd.result);
        return;
    }
    uint64_t now = sitl_vehicle_us(s);
    int rc;
    switch (c.command) {
    case MAV_CMD_COMPONENT_ARM_DISARM:
        if (c.param1 > 0.5f && fc_core_battery_low(&s->core)) {
            deny(s, rx, c.command, "low battery: arming refused");
            break;
        }
        if (c.param1 > 0.5f) {
            rc = fc_core_arm(&s->core, now);
        } else if (c.param2 == EMERGENCY_MAGIC) {
            fc_core_emergency_stop(&s->core, now);
            rc = FC_OK;
            sitl_statustext(s, MAV_SEVERITY_CRITICAL, "emergency stop");
        } else {
            rc = fc_core_disarm(&s->core, now);
        }
        command_ack(s, rx, c.command, result_of(rc));
        break;
    case MAV_CMD_NAV_TAKEOFF:
        if (isnan(c.param7)) c.param7 = TAKEOFF_DEFAULT_HEIGHT_M; /* NaN: "the default" (MAVSDK, PX4) */
        if (!isfinite(c.param7) || c.param7 < 0.0f || c.param7 > TAKEOFF_MAX_HEIGHT_M) {
            deny(s, rx, c.command, "takeoff: height (param7) not in 0..10 m");
            break;
        }
        if (fc_core_battery_low(&s->core)) {
            deny(s, rx, c.command, "low battery: takeoff refused");
            break;
        }
        rc = fc_core_takeoff(&s->core, now, c.param7, 0.0f);
        command_ack(s, rx, c.command, result_of(rc));
        if (rc == FC_ERR_STATE && !fc_core_aided(&s->core)) {
            sitl_statustext(s, MAV_SEVERITY_WARNING, "takeoff: no live position aiding (IMU only)");
        }
        break;
    case MAV_CMD_NAV_LAND:
        rc = fc_core_land(&s->core, now, 0.0f);
        command_ack(s, rx, c.command, result_of(rc));
        break;
    case MAV_CMD_GCS_TRAJECTORY_START:
        start_trajectory(s, rx, &c);
        break;
    case MAV_CMD_REQUEST_MESSAGE:
    case MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES: {
        const float id = c.command == MAV_CMD_REQUEST_MESSAGE ? c.param1 : (float)MAVLINK_MSG_ID_AUTOPILOT_VERSION;
        int known = 1;
        if (id == (float)MAVLINK_MSG_ID_AUTOPILOT_VERSION) sitl_send_autopilot_version(s);
        else if (id == (float)MAVLINK_MSG_ID_HOME_POSITION) sitl_send_home(s);
        else if (id == (float)MAVLINK_MSG_ID_EXTENDED_SYS_STATE) sitl_send_extended_state(s);
        else known = 0;
        command_ack(s, rx, c.command, known ? MAV_RESULT_ACCEPTED : MAV_RESULT_UNSUPPORTED);
        break;
    }
    default:
        command_ack(s, rx, c.command, MAV_RESULT_UNSUPPORTED);
        break;
    }
}
