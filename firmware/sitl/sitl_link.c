/* The outgoing datagram (sitl_link.h), the one MAVLink channel state (sitl_mavlink.h)
 * and the vehicle clock (sitl_vehicle.h). */
#define _GNU_SOURCE
#include <string.h>
#include <sys/socket.h>
#include <time.h>

#include "sitl_link.h"

mavlink_status_t m_mavlink_status[MAVLINK_COMM_NUM_BUFFERS];
mavlink_message_t m_mavlink_buffer[MAVLINK_COMM_NUM_BUFFERS];

uint64_t sitl_mono_ns(void) {
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (uint64_t)ts.tv_sec * 1000000000ull + (uint64_t)ts.tv_nsec;
}

uint64_t sitl_vehicle_us(const sitl *s) { return s->sim_us + s->o.clock_offset_us; }

/* The vehicle clock right now, in ns: between ticks in wall-clock mode (TIMESYNC wants
 * the instant of reception, not the last tick), the paused time in lock-step. */
int64_t sitl_vehicle_now_ns(const sitl *s) {
    if (s->o.lockstep || s->o.free_run_s > 0.0) {
        return (int64_t)(sitl_vehicle_us(s) * 1000ull);
    }
    return (int64_t)(sitl_mono_ns() - s->boot_mono_ns + s->o.clock_offset_us * 1000ull);
}

void sitl_flush_out(sitl *s) {
    if (s->out_len == 0) return;
    if (s->o.remote_port > 0) {
        /* destination is always 127.0.0.1 (set once in main) */
        sendto(s->mav_fd, s->out, s->out_len, MSG_DONTWAIT, (struct sockaddr *)&s->remote,
               sizeof(s->remote));
    }
    s->out_len = 0;
}

void sitl_send_msg(sitl *s, mavlink_message_t *m) {
    uint8_t buf[MAVLINK_MAX_PACKET_LEN];
    uint16_t n = mavlink_msg_to_send_buffer(buf, m);
    if (s->out_len + n > UDP_MAX) sitl_flush_out(s);
    memcpy(s->out + s->out_len, buf, n);
    s->out_len += n;
    s->frames_tx++;
}

void sitl_statustext(sitl *s, uint8_t severity, const char *text) {
    mavlink_message_t m;
    mavlink_statustext_t st;
    memset(&st, 0, sizeof(st));
    st.severity = severity;
    size_t n = strlen(text);
    memcpy(st.text, text, n < sizeof(st.text) ? n : sizeof(st.text)); /* no NUL needed at 50 */
    mavlink_msg_statustext_encode_chan((uint8_t)s->o.id, COMP_AUTOPILOT, MAVLINK_COMM_0, &m, &st);
    sitl_send_msg(s, &m);
    sitl_crtp_console(&s->crtp, text); /* the same line on the CRTP console */
}
