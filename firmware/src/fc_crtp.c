/* CRTP service layer: dispatch, link, platform and supervisor (fc_crtp.h). The reply
 * queue, console and codecs are fc_crtp_link.c; the other services are in
 * fc_crtp_log.c, fc_crtp_param.c, fc_crtp_mem.c and fc_crtp_hl.c (fc_crtp_ports.h). */
#include "fc_crtp.h"
#include "fc_crtp_ports.h"

#include <math.h>
#include <string.h>

/* What the link service's source channel answers: cflib reads the first 18 bytes as
 * the identification of a Crazyflie that speaks the versioned protocol (and then
 * asks the platform service for the version); anything else makes it fall back to
 * protocol version -1 (v1 TOCs, no supervisor). */
static const char LINK_IDENT[] = "Bitcraze Crazyflie";

#define LINK_ECHO 0
#define LINK_SOURCE 1
#define PLATFORM_COMMAND 0
#define PLATFORM_VERSION 1
#define PLATFORM_REQUEST_ARMING 1
#define VERSION_GET_PROTOCOL 0
#define VERSION_GET_FIRMWARE 1
#define SUP_INFO 0
#define SUP_COMMAND 1
#define SUP_GET_STATE 0x0C
#define SUP_ARM 0x01
#define SUP_RECOVER 0x02
#define SUP_ESTOP 0x03
#define SUP_ESTOP_WATCHDOG 0x04
#define SUP_RESPONSE 0x80

/* ---- lifetime ---- */
void fc_crtp_init(fc_crtp *s, fc_core *core, fc_params *params) {
    memset(s, 0, sizeof(*s));
    s->core = core;
    s->params = params;
    s->defaults = fc_params_by_name(params->name);
    if (s->defaults == 0) {
        s->defaults = params;
    }
    s->en_high_level = 1;
    s->estimator_param = params->estimator == FC_ESTIMATOR_PERFECT ? 0u : 2u;
    s->playing_id = -1;
    s->vbat = 4.2f;
    for (uint32_t i = 0; i < FC_TRAJ_CAPACITY; i++) {
        s->image[i].type = FC_PIECE_POLY7;
    }
}

void fc_crtp_set_host(fc_crtp *s, float vbat, uint8_t sensor_set) {
    if (isfinite(vbat)) {
        s->vbat = vbat;
    }
    s->sensor_set = sensor_set;
}

static uint32_t console_next(fc_crtp *s, uint8_t *out) {
    uint32_t n = 0;
    while (n < FC_CRTP_MAX_DATA && s->con_count > 0) {
        char c = s->console[s->con_head];
        s->con_head = (uint16_t)((s->con_head + 1u) % FC_CRTP_CONSOLE_BYTES);
        s->con_count--;
        out[1 + n++] = (uint8_t)c;
        if (c == '\n') {
            break; /* one line per packet at most: cflib decodes each packet alone */
        }
    }
    out[0] = (uint8_t)((FC_CRTP_PORT_CONSOLE << 4) | 0x0C);
    return 1 + n;
}

uint32_t fc_crtp_next(fc_crtp *s, uint64_t now_us, uint8_t *out, uint32_t cap) {
    if (cap < FC_CRTP_MAX_PACKET) {
        return 0;
    }
    s->now_us = now_us;
    if (s->tx_count > 0) {
        const fc_crtp_packet *p = &s->tx[s->tx_head];
        out[0] = p->header;
        memcpy(out + 1, p->data, p->size);
        s->tx_head = (uint8_t)((s->tx_head + 1u) % FC_CRTP_TX_SLOTS);
        s->tx_count--;
        return 1u + p->size;
    }
    uint32_t n = fc_crtp_log_next(s, now_us, out, cap);
    if (n > 0) {
        return n;
    }
    if (s->con_count > 0) {
        return console_next(s, out);
    }
    return 0;
}

/* ---- link, platform, supervisor ---- */
static int link_packet(fc_crtp *s, uint8_t channel, const uint8_t *d, uint32_t n) {
    if (channel == LINK_ECHO) {
        (void)fc_crtp_reply(s, FC_CRTP_PORT_LINK, LINK_ECHO, d, n);
    } else if (channel == LINK_SOURCE) {
        (void)fc_crtp_reply(s, FC_CRTP_PORT_LINK, LINK_SOURCE, (const uint8_t *)LINK_IDENT,
                            sizeof(LINK_IDENT) - 1u);
    } else if (channel == 3 && n == 0) {
        /* the null packet (cflib's udp:// scan probe): answer with one */
        (void)fc_crtp_reply(s, FC_CRTP_PORT_LINK, 3, d, 0);
    }
    return FC_OK; /* sink (2): swallowed */
}

static int is_armed(fc_mode m) { return m != FC_MODE_IDLE && m != FC_MODE_EMERGENCY; }

static int arm_request(fc_crtp *s, int arm) {
    fc_mode m = fc_core_mode(s->core);
    if (arm) {
        return m == FC_MODE_ARMED ? FC_OK : fc_core_arm(s->core, s->now_us);
    }
    return m == FC_MODE_IDLE ? FC_OK : fc_core_disarm(s->core, s->now_us);
}

static int platform_packet(fc_crtp *s, uint8_t channel, const uint8_t *d, uint32_t n) {
    if (n < 1) {
        return FC_ERR_INVALID;
    }
    if (channel == PLATFORM_VERSION) {
        uint8_t r[1 + 8];
        r[0] = d[0];
        if (d[0] == VERSION_GET_PROTOCOL) {
            r[1] = FC_CRTP_PROTOCOL_VERSION;
            (void)fc_crtp_reply(s, FC_CRTP_PORT_PLATFORM, channel, r, 2);
        } else if (d[0] == VERSION_GET_FIRMWARE) {
            memcpy(r + 1, "gcs-fc", 6);
            (void)fc_crtp_reply(s, FC_CRTP_PORT_PLATFORM, channel, r, 7);
        }
        return FC_OK;
    }
    if (channel == PLATFORM_COMMAND && d[0] == PLATFORM_REQUEST_ARMING && n >= 2) {
        (void)arm_request(s, d[1] != 0);
    }
    return FC_OK;
}

static uint16_t supervisor_bits(const fc_crtp *s) {
    const fc_core *c = s->core;
    fc_mode m = fc_core_mode(c);
    uint16_t b = 0;
    b |= (uint16_t)(m == FC_MODE_IDLE) << 0;                        /* can be armed */
    b |= (uint16_t)is_armed(m) << 1;                                /* is armed */
    b |= (uint16_t)1u << 2;                                         /* auto-armed at takeoff */
    b |= (uint16_t)is_armed(m) << 3;                                /* can fly */
    b |= (uint16_t)fc_commander_flying(&c->commander) << 4;         /* is flying */
    b |= (uint16_t)(m == FC_MODE_EMERGENCY) << 6;                   /* locked */
    b |= (uint16_t)(m == FC_MODE_FOLLOW) << 8;                      /* HL control active */
    b |= (uint16_t)(c->commander.player.finished != 0) << 9;        /* HL trajectory done */
    return b;
}

static int supervisor_packet(fc_crtp *s, uint8_t channel, const uint8_t *d, uint32_t n) {
    if (n < 1) {
        return FC_ERR_INVALID;
    }
    uint8_t r[3];
    r[0] = (uint8_t)(d[0] | SUP_RESPONSE);
    if (channel == SUP_INFO && d[0] == SUP_GET_STATE) {
        fc_crtp_put_u16(r + 1, supervisor_bits(s));
        (void)fc_crtp_reply(s, FC_CRTP_PORT_SUPERVISOR, channel, r, 3);
    } else if (channel == SUP_COMMAND && d[0] == SUP_ARM && n >= 2) {
        r[1] = arm_request(s, d[1] != 0) == FC_OK;
        r[2] = (uint8_t)is_armed(fc_core_mode(s->core));
        (void)fc_crtp_reply(s, FC_CRTP_PORT_SUPERVISOR, channel, r, 3);
    } else if (channel == SUP_COMMAND && d[0] == SUP_RECOVER) {
        /* out of a latched emergency stop, on the ground only */
        int ok = fc_core_mode(s->core) == FC_MODE_EMERGENCY && fc_core_disarm(s->core, s->now_us) == FC_OK;
        r[1] = (uint8_t)ok;
        r[2] = (uint8_t)(fc_core_mode(s->core) != FC_MODE_EMERGENCY);
        (void)fc_crtp_reply(s, FC_CRTP_PORT_SUPERVISOR, channel, r, 3);
    } else if (channel == SUP_COMMAND && d[0] == SUP_ESTOP) {
        fc_core_emergency_stop(s->core, s->now_us);
        fc_crtp_console(s, "emergency stop");
    } else if (channel == SUP_COMMAND && d[0] == SUP_ESTOP_WATCHDOG) {
        s->watchdog_on = 1;
        s->watchdog_deadline_us = s->now_us + FC_CRTP_WATCHDOG_US;
    }
    return FC_OK;
}

void fc_crtp_tick(fc_crtp *s, uint64_t now_us) {
    s->now_us = now_us;
    if (s->watchdog_on && now_us > s->watchdog_deadline_us) {
        s->watchdog_on = 0;
        if (fc_core_mode(s->core) != FC_MODE_EMERGENCY) {
            fc_core_emergency_stop(s->core, now_us);
            fc_crtp_console(s, "emergency stop: watchdog expired");
        }
    }
}

int fc_crtp_receive(fc_crtp *s, const uint8_t *packet, uint32_t len, uint64_t now_us) {
    if (packet == 0 || len < 1 || len > FC_CRTP_MAX_PACKET) {
        s->rx_bad++;
        return FC_ERR_INVALID;
    }
    s->now_us = now_us;
    const uint8_t port = (uint8_t)(packet[0] >> 4), channel = (uint8_t)(packet[0] & 0x03u);
    const uint8_t *d = packet + 1;
    const uint32_t n = len - 1u;
    int rc;
    switch (port) {
    case FC_CRTP_PORT_LINK: rc = link_packet(s, channel, d, n); break;
    case FC_CRTP_PORT_PLATFORM: rc = platform_packet(s, channel, d, n); break;
    case FC_CRTP_PORT_SUPERVISOR: rc = supervisor_packet(s, channel, d, n); break;
    case FC_CRTP_PORT_LOG: rc = fc_crtp_log_packet(s, channel, d, n); break;
    case FC_CRTP_PORT_PARAM: rc = fc_crtp_param_packet(s, channel, d, n); break;
    case FC_CRTP_PORT_MEM: rc = fc_crtp_mem_packet(s, channel, d, n); break;
    case FC_CRTP_PORT_HL: rc = fc_crtp_hl_packet(s, channel, d, n); break;
    case FC_CRTP_PORT_LOCALIZATION: rc = fc_crtp_loc_packet(s, channel, d, n); break;
    default: /* console (uplink), low-level setpoints, unknown ports */
        s->ignored++;
        rc = FC_OK;
        break;
    }
    if (rc != FC_OK) {
        s->rx_bad++;
        return rc;
    }
    s->rx++;
    fc_core_heartbeat(s->core, now_us);
    return FC_OK;
}
