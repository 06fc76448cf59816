/* Ground frames in: parsing the socket's datagrams, the lock-step grant, the upload
 * and read-back of trajectories, parameter requests, TIMESYNC, a lab's motion capture,
 * and COMMAND_LONG (sitl_commands.c). */
#define _GNU_SOURCE
#include <math.h>
#include <string.h>
#include <sys/socket.h>

#include "sitl_commands.h"
#include "sitl_frames.h"
#include "sitl_input.h"
#include "sitl_link.h"
#include "sitl_telemetry.h"

static void handle_param_request(sitl *s, const mavlink_message_t *rx) {
    if (rx->msgid == MAVLINK_MSG_ID_PARAM_REQUEST_READ) {
        mavlink_param_request_read_t r;
        mavlink_msg_param_request_read_decode(rx, &r);
        if (r.target_system != s->o.id && r.target_system != 0) return;
        char id[17];
        memcpy(id, r.param_id, 16);
        id[16] = 0;
        if (!(r.param_index == 0 || (r.param_index < 0 && !strcmp(id, FC_SHARED_CAPACITY_PARAM)))) return;
    }
    sitl_send_capacity_param(s);
}


static void send_upload_out(sitl *s, const mavlink_message_t *rx, const sitl_upload_out *o) {
    mavlink_message_t m;
    if (o->action == SITL_UP_REQUEST) {
        mavlink_msg_trajectory_piece_request_pack_chan((uint8_t)s->o.id, COMP_AUTOPILOT, MAVLINK_COMM_0,
                                                       &m, rx->sysid, rx->compid, o->upload_id, o->seq);
        sitl_send_msg(s, &m);
    } else if (o->action == SITL_UP_ACK) {
        if (o->result == GCS_TRAJECTORY_UPLOAD_INVALID) sitl_report_refusal(s, "upload refused", &s->upload.refusal);
        mavlink_msg_trajectory_upload_ack_pack_chan((uint8_t)s->o.id, COMP_AUTOPILOT, MAVLINK_COMM_0, &m,
                                                    rx->sysid, rx->compid, o->upload_id, o->result,
                                                    o->count, o->crc32);
        sitl_send_msg(s, &m);
    }
}

/* A committed piece read back (TRAJECTORY_PIECE_REQUEST with upload id 0). */
static void handle_readback(sitl *s, const mavlink_message_t *rx, uint16_t seq) {
    const fc_piece *p = sitl_upload_committed(&s->upload, &s->core, seq);
    if (!p) return;
    float coeffs[32];
    for (int a = 0; a < 4; a++)
        for (int i = 0; i < FC_PIECE_COEFFS; i++) coeffs[a * FC_PIECE_COEFFS + i] = p->c[a][i];
    mavlink_message_t m;
    mavlink_msg_trajectory_piece_pack_chan((uint8_t)s->o.id, COMP_AUTOPILOT, MAVLINK_COMM_0, &m,
                                           rx->sysid, rx->compid, 0, seq, s->upload.committed_count,
                                           p->type, p->duration, coeffs);
    sitl_send_msg(s, &m);
}

/* Lock-step: a SIM_CLOCK grant for this vehicle. Returns 1 when it was one. */
static int take_grant(sitl *s, const mavlink_message_t *rx) {
    if (rx->msgid != MAVLINK_MSG_ID_SIM_CLOCK) return 0;
    mavlink_sim_clock_t g;
    mavlink_msg_sim_clock_decode(rx, &g);
    if (!s->o.lockstep || (g.target_system != s->o.id && g.target_system != 0)) return 1;
    s->grant_us = (g.time_usec / 1000u) * 1000u; /* whole ticks only */
    s->grant_pending = 1;
    return 1;
}

/* A lab's motion-capture bridge (gcs.mocap): ATT_POS_MOCAP, position in NED stamped
 * with the vehicle time of the camera exposure, the position variances in
 * covariance[0], [6], [11] (NaN: the core's mocap_sigma). Fed to the core as a mocap
 * position at that time (the core has no attitude update: q is not used). Stamps in the
 * future, or before boot, are taken as now. Not with perfect sensors. */
static void feed_ground_mocap(sitl *s, const mavlink_message_t *rx) {
    if (s->sens.set == SITL_SENSORS_PERFECT) return;
    mavlink_att_pos_mocap_t mc;
    mavlink_msg_att_pos_mocap_decode(rx, &mc);
    const float ned[3] = {mc.x, mc.y, mc.z};
    float enu[3];
    sitl_enu_to_ned(ned, enu); /* the axis swap is its own inverse */
    if (!isfinite(enu[0]) || !isfinite(enu[1]) || !isfinite(enu[2])) return;
    float sigma = 0.0f; /* the core's default */
    const float var = (mc.covariance[0] + mc.covariance[6] + mc.covariance[11]) / 3.0f;
    if (isfinite(var) && var > 0.0f && var < 1.0f) sigma = sqrtf(var);
    uint64_t now = sitl_vehicle_us(s), t = mc.time_usec;
    if (t == 0 || t > now || t < s->o.clock_offset_us) t = now;
    fc_core_feed_mocap(&s->core, t, fc_vec3_make(enu[0], enu[1], enu[2]), sigma);
}

/* Handles one ground frame; returns 1 when it was a lock-step grant (the caller steps
 * to it before reading on). */
static int handle_frame(sitl *s, const mavlink_message_t *rx) {
    if (rx->sysid == s->o.id) return 0; /* our own frames (loopback echo) */
    if (take_grant(s, rx)) return s->grant_pending; /* the clock is not a sign of life */
    fc_core_heartbeat(&s->core, sitl_vehicle_us(s)); /* any valid ground frame: link alive */
    sitl_upload_out o;
    switch (rx->msgid) {
    case MAVLINK_MSG_ID_COMMAND_LONG:
        sitl_handle_command(s, rx);
        break;
    case MAVLINK_MSG_ID_PARAM_REQUEST_READ:
    case MAVLINK_MSG_ID_PARAM_REQUEST_LIST:
        handle_param_request(s, rx);
        break;
    case MAVLINK_MSG_ID_TIMESYNC: {
        mavlink_timesync_t ts;
        mavlink_msg_timesync_decode(rx, &ts);
        if (ts.tc1 == 0) {
            mavlink_message_t m;
            mavlink_timesync_t r = {.tc1 = sitl_vehicle_now_ns(s), .ts1 = ts.ts1};
            mavlink_msg_timesync_encode_chan((uint8_t)s->o.id, COMP_AUTOPILOT, MAVLINK_COMM_0, &m, &r);
            sitl_send_msg(s, &m);
            sitl_flush_out(s); /* answer at once: latency matters here */
        }
        break;
    }
    case MAVLINK_MSG_ID_TRAJECTORY_UPLOAD_START: {
        mavlink_trajectory_upload_start_t u;
        mavlink_msg_trajectory_upload_start_decode(rx, &u);
        if (u.target_system != s->o.id) break;
        sitl_upload_start(&s->upload, &s->core, u.upload_id, u.count, u.crc32, &o);
        send_upload_out(s, rx, &o);
        break;
    }
    case MAVLINK_MSG_ID_TRAJECTORY_PIECE: {
        mavlink_trajectory_piece_t p;
        mavlink_msg_trajectory_piece_decode(rx, &p);
        if (p.target_system != s->o.id) break;
        sitl_upload_piece(&s->upload, &s->core, p.upload_id, p.seq, p.piece_type, p.duration,
                          p.coeffs, &o);
        send_upload_out(s, rx, &o);
        break;
    }
    case MAVLINK_MSG_ID_ATT_POS_MOCAP:
        feed_ground_mocap(s, rx);
        break;
    case MAVLINK_MSG_ID_TRAJECTORY_PIECE_REQUEST: {
        mavlink_trajectory_piece_request_t r;
        mavlink_msg_trajectory_piece_request_decode(rx, &r);
        if (r.target_system != s->o.id || r.upload_id != 0) break;
        handle_readback(s, rx, r.seq);
        break;
    }
    default:
        break;
    }
    sitl_report_mode(s); /* a command may change the mode while paused */
    return 0;
}

/* Parses the buffered input; stops after a lock-step grant (the rest waits for it). */
static void parse_input(sitl *s) {
    while (s->rx_pos < s->rx_len && !s->grant_pending) {
        uint8_t r = mavlink_frame_char(MAVLINK_COMM_0, s->rx_buf[s->rx_pos++], &s->rx_msg, s->rx_status);
        if (r == MAVLINK_FRAMING_OK) {
            handle_frame(s, &s->rx_msg);
        } else if (r == MAVLINK_FRAMING_BAD_CRC || r == MAVLINK_FRAMING_BAD_SIGNATURE) {
            s->frames_bad++;
        }
    }
}

/* Reads and handles ground frames until the socket is empty or a grant is pending. */
void sitl_poll_mav(sitl *s) {
    for (;;) {
        parse_input(s);
        if (s->grant_pending) break;
        struct sockaddr_in from;
        socklen_t fl = sizeof(from);
        ssize_t n = recvfrom(s->mav_fd, s->rx_buf, sizeof(s->rx_buf), MSG_DONTWAIT,
                             (struct sockaddr *)&from, &fl);
        if (n <= 0) break;
        s->rx_len = (size_t)n;
        s->rx_pos = 0;
    }
    sitl_flush_out(s);
}
