/* CRTP log service (fc_crtp.h): the TOC of loggable variables (v1 and v2, with a CRC
 * so that cflib's TOC cache can skip the download), and log blocks (v1/v2 create and
 * append, delete, start with a period, stop, reset) sent as data packets
 * [block id, 24-bit time ms, values...] on channel 2.
 * Stock names where the Crazyflie has them (units as the stock firmware logs them:
 * metres, m/s, degrees for roll/pitch/yaw, deg/s for gyro, volts), ours in group fc. */
#include "fc_crtp_ports.h"

#include <math.h>
#include <string.h>

#define CH_TOC 0
#define CH_SETTINGS 1
#define CH_DATA 2
#define CMD_CREATE 0
#define CMD_APPEND 1
#define CMD_DELETE 2
#define CMD_START 3
#define CMD_STOP 4
#define CMD_RESET 5
#define CMD_CREATE_V2 6
#define CMD_APPEND_V2 7

/* log type ids (cflib LogTocElement.types) */
#define LT_U8 0x01
#define LT_U16 0x02
#define LT_U32 0x03
#define LT_I8 0x04
#define LT_I16 0x05
#define LT_I32 0x06
#define LT_FLOAT 0x07
#define LT_FP16 0x08

enum {
    V_X, V_Y, V_Z, V_VX, V_VY, V_VZ, V_ROLL, V_PITCH, V_YAW, V_QX, V_QY, V_QZ, V_QW,
    V_VARPX, V_VARPY, V_VARPZ, V_VBAT, V_PMSTATE, V_GYROX, V_GYROY, V_GYROZ,
    V_TX, V_TY, V_TZ, V_TVX, V_TVY, V_TVZ, V_TYAW,
    V_MODE, V_LINKLOST, V_TRAJSTATUS, V_REFUSAL, V_SPFAULTS, V_VARVX, V_VARVY, V_VARVZ,
    V_OMEGA1, V_OMEGA2, V_OMEGA3, V_OMEGA4, V_TRAJSTART, V_TRAJSTARTUS, V_COUNT
};

static const fc_crtp_toc_entry LOG_TOC[V_COUNT] = {
    {"stateEstimate", "x", LT_FLOAT}, {"stateEstimate", "y", LT_FLOAT},
    {"stateEstimate", "z", LT_FLOAT}, {"stateEstimate", "vx", LT_FLOAT},
    {"stateEstimate", "vy", LT_FLOAT}, {"stateEstimate", "vz", LT_FLOAT},
    {"stateEstimate", "roll", LT_FLOAT}, {"stateEstimate", "pitch", LT_FLOAT},
    {"stateEstimate", "yaw", LT_FLOAT}, {"stateEstimate", "qx", LT_FLOAT},
    {"stateEstimate", "qy", LT_FLOAT}, {"stateEstimate", "qz", LT_FLOAT},
    {"stateEstimate", "qw", LT_FLOAT}, {"kalman", "varPX", LT_FLOAT},
    {"kalman", "varPY", LT_FLOAT}, {"kalman", "varPZ", LT_FLOAT},
    {"pm", "vbat", LT_FLOAT}, {"pm", "state", LT_I8},
    {"gyro", "x", LT_FLOAT}, {"gyro", "y", LT_FLOAT}, {"gyro", "z", LT_FLOAT},
    {"ctrltarget", "x", LT_FLOAT}, {"ctrltarget", "y", LT_FLOAT},
    {"ctrltarget", "z", LT_FLOAT}, {"ctrltarget", "vx", LT_FLOAT},
    {"ctrltarget", "vy", LT_FLOAT}, {"ctrltarget", "vz", LT_FLOAT},
    {"ctrltarget", "yaw", LT_FLOAT},
    {"fc", "mode", LT_U8}, {"fc", "linkLost", LT_U8}, {"fc", "trajStatus", LT_U8},
    {"fc", "refusal", LT_U8}, {"fc", "spFaults", LT_U32},
    {"fc", "varVX", LT_FLOAT}, {"fc", "varVY", LT_FLOAT}, {"fc", "varVZ", LT_FLOAT},
    {"fc", "omega1", LT_FLOAT}, {"fc", "omega2", LT_FLOAT}, {"fc", "omega3", LT_FLOAT},
    {"fc", "omega4", LT_FLOAT},
    {"fc", "trajStart", LT_U32}, /* vehicle ms the running (or last) trajectory started at */
    {"fc", "trajStartUs", LT_U32}, /* the same in us, modulo 2^31 (start skews under 1 ms) */
};

static uint32_t type_size(uint8_t t) {
    switch (t) {
    case LT_U8: case LT_I8: return 1;
    case LT_U16: case LT_I16: case LT_FP16: return 2;
    case LT_U32: case LT_I32: case LT_FLOAT: return 4;
    default: return 0;
    }
}

uint16_t fc_crtp_log_toc_count(void) { return (uint16_t)V_COUNT; }

uint32_t fc_crtp_log_toc_crc(void) { return fc_crtp_toc_crc(LOG_TOC, V_COUNT); }

static int toc_packet(fc_crtp *s, const uint8_t *d, uint32_t n) {
    static const uint8_t blocks[2] = {FC_CRTP_LOG_BLOCKS, FC_CRTP_LOG_BLOCK_BYTES}; /* sizes */
    uint8_t r[FC_CRTP_MAX_DATA];
    uint32_t m = fc_crtp_toc_answer(LOG_TOC, V_COUNT, d, n, blocks, sizeof(blocks), r);
    if (m == 0) {
        return FC_ERR_INVALID; /* the stock vehicle does not answer an unknown id either */
    }
    (void)fc_crtp_reply(s, FC_CRTP_PORT_LOG, CH_TOC, r, m);
    return FC_OK;
}

/* ---- values ---- */
static float rad2deg(float r) { return r * 57.29577951f; }

static void euler_deg(fc_quat q, float *roll, float *pitch, float *yaw) {
    float sinp = 2.0f * (q.w * q.y - q.z * q.x);
    sinp = sinp > 1.0f ? 1.0f : (sinp < -1.0f ? -1.0f : sinp);
    *roll = rad2deg(atan2f(2.0f * (q.w * q.x + q.y * q.z), 1.0f - 2.0f * (q.x * q.x + q.y * q.y)));
    *pitch = rad2deg(asinf(sinp));
    *yaw = rad2deg(atan2f(2.0f * (q.w * q.z + q.x * q.y), 1.0f - 2.0f * (q.y * q.y + q.z * q.z)));
}

/* Stock sign convention for stateEstimate.pitch: positive nose down (it logs -pitch of
 * the right-handed angle); roll and yaw as right-handed FLU/ENU angles. */
static float value_of(const fc_crtp *s, uint32_t var, const fc_estimate *e, int *is_int, int32_t *iv) {
    const fc_core *c = s->core;
    const fc_setpoint *sp = fc_core_setpoint(c);
    float r, p, y;
    *is_int = 0;
    switch (var) {
    case V_X: return e->pos.x;
    case V_Y: return e->pos.y;
    case V_Z: return e->pos.z;
    case V_VX: return e->vel.x;
    case V_VY: return e->vel.y;
    case V_VZ: return e->vel.z;
    case V_ROLL: euler_deg(e->q, &r, &p, &y); return r;
    case V_PITCH: euler_deg(e->q, &r, &p, &y); return -p;
    case V_YAW: euler_deg(e->q, &r, &p, &y); return y;
    case V_QX: return e->q.x;
    case V_QY: return e->q.y;
    case V_QZ: return e->q.z;
    case V_QW: return e->q.w;
    case V_VARPX: return e->pos_var[0];
    case V_VARPY: return e->pos_var[1];
    case V_VARPZ: return e->pos_var[2];
    case V_VBAT: return s->vbat;
    case V_GYROX: return rad2deg(e->omega.x);
    case V_GYROY: return rad2deg(e->omega.y);
    case V_GYROZ: return rad2deg(e->omega.z);
    case V_TX: return sp->pos.x;
    case V_TY: return sp->pos.y;
    case V_TZ: return sp->pos.z;
    case V_TVX: return sp->vel.x;
    case V_TVY: return sp->vel.y;
    case V_TVZ: return sp->vel.z;
    case V_TYAW: return rad2deg(sp->yaw);
    case V_VARVX: return e->vel_var[0];
    case V_VARVY: return e->vel_var[1];
    case V_VARVZ: return e->vel_var[2];
    case V_OMEGA1: case V_OMEGA2: case V_OMEGA3: case V_OMEGA4:
        return fc_core_motors(c)->omega[var - V_OMEGA1];
    default: break;
    }
    *is_int = 1;
    switch (var) {
    case V_PMSTATE: *iv = s->vbat < 3.2f ? 3 : 0; break; /* 0 battery, 3 low power */
    case V_MODE: *iv = (int32_t)fc_core_mode(c); break;
    case V_LINKLOST: *iv = c->commander.link_lost; break;
    case V_TRAJSTATUS: *iv = c->traj.status; break;
    case V_REFUSAL: *iv = fc_core_trajectory_refusal(c)->rule; break;
    case V_SPFAULTS: *iv = (int32_t)(fc_core_setpoint_faults(c) & 0x7FFFFFFFu); break;
    case V_TRAJSTART: *iv = (int32_t)((c->commander.player.start_us / 1000u) & 0x7FFFFFFFu); break;
    case V_TRAJSTARTUS: *iv = (int32_t)(c->commander.player.start_us & 0x7FFFFFFFu); break;
    default: *iv = 0; break;
    }
    return 0.0f;
}

/* IEEE half from float, round to nearest (overflow to infinity, NaN kept). */
static uint16_t to_half(float f) {
    uint32_t u;
    memcpy(&u, &f, 4);
    uint16_t sign = (uint16_t)((u >> 16) & 0x8000u);
    int32_t exp = (int32_t)((u >> 23) & 0xFFu) - 127 + 15;
    uint32_t man = u & 0x7FFFFFu;
    if (((u >> 23) & 0xFFu) == 0xFFu) {
        return (uint16_t)(sign | 0x7C00u | (man ? 0x200u : 0u));
    }
    if (exp >= 31) {
        return (uint16_t)(sign | 0x7C00u);
    }
    if (exp <= 0) {
        if (exp < -10) {
            return sign;
        }
        man |= 0x800000u;
        uint32_t shift = (uint32_t)(14 - exp);
        uint32_t h = (man + (1u << (shift - 1u))) >> shift;
        return (uint16_t)(sign | h);
    }
    uint32_t h = ((uint32_t)exp << 10) | (man >> 13);
    h += (man >> 12) & 1u; /* round */
    return (uint16_t)(sign | h);
}

static int32_t clamp_int(float v, int32_t lo, int32_t hi) {
    if (!(v == v)) {
        return 0;
    }
    if (v <= (float)lo) {
        return lo;
    }
    if (v >= (float)hi) {
        return hi;
    }
    return (int32_t)v;
}

/* One value as the fetch type asks (converted like a C cast, saturated). */
static uint32_t encode_value(uint8_t fetch, int is_int, int32_t iv, float fv, uint8_t *out) {
    float f = is_int ? (float)iv : fv;
    switch (fetch) {
    case LT_FLOAT: fc_crtp_put_f32(out, f); return 4;
    case LT_FP16: fc_crtp_put_u16(out, to_half(f)); return 2;
    case LT_U8: out[0] = (uint8_t)(is_int ? (iv < 0 ? 0 : (iv > 255 ? 255 : iv)) : clamp_int(f, 0, 255)); return 1;
    case LT_I8: out[0] = (uint8_t)(int8_t)(is_int ? (iv < -128 ? -128 : (iv > 127 ? 127 : iv)) : clamp_int(f, -128, 127)); return 1;
    case LT_U16: fc_crtp_put_u16(out, (uint16_t)(is_int ? (iv < 0 ? 0 : (iv > 65535 ? 65535 : iv)) : clamp_int(f, 0, 65535))); return 2;
    case LT_I16: fc_crtp_put_u16(out, (uint16_t)(int16_t)(is_int ? (iv < -32768 ? -32768 : (iv > 32767 ? 32767 : iv)) : clamp_int(f, -32768, 32767))); return 2;
    case LT_U32: fc_crtp_put_u32(out, (uint32_t)(is_int ? (iv < 0 ? 0 : iv) : clamp_int(f, 0, INT32_MAX))); return 4;
    case LT_I32: fc_crtp_put_u32(out, (uint32_t)(is_int ? iv : clamp_int(f, INT32_MIN + 128, INT32_MAX - 128))); return 4;
    default: return 0;
    }
}

/* ---- blocks ---- */
static fc_crtp_log_block *find_block(fc_crtp *s, uint8_t id) {
    for (uint32_t i = 0; i < FC_CRTP_LOG_BLOCKS; i++) {
        if (s->blocks[i].used && s->blocks[i].id == id) {
            return &s->blocks[i];
        }
    }
    return 0;
}

/* Adds entries (type byte, id of width 1 or 2) to b; nothing when any is wrong. */
static uint8_t add_vars(fc_crtp_log_block *b, const uint8_t *d, uint32_t n, uint32_t width) {
    const uint32_t step = 1u + width;
    if (n % step != 0) {
        return FC_CRTP_EINVAL;
    }
    uint32_t vars = b->n_vars, bytes = b->bytes;
    for (uint32_t at = 0; at < n; at += step) {
        uint8_t fetch = (uint8_t)(d[at] & 0x0Fu);
        uint32_t id = width == 2 ? fc_crtp_get_u16(d + at + 1) : d[at + 1];
        if (id >= V_COUNT) {
            return FC_CRTP_ENOENT;
        }
        uint32_t sz = type_size(fetch);
        if (sz == 0) {
            return FC_CRTP_EINVAL;
        }
        if (bytes + sz > FC_CRTP_LOG_BLOCK_BYTES || vars >= FC_CRTP_LOG_BLOCK_BYTES) {
            return FC_CRTP_E2BIG;
        }
        bytes += sz;
        vars++;
    }
    for (uint32_t at = 0; at < n; at += step) {
        b->fetch[b->n_vars] = (uint8_t)(d[at] & 0x0Fu);
        b->var[b->n_vars] = (uint16_t)(width == 2 ? fc_crtp_get_u16(d + at + 1) : d[at + 1]);
        b->n_vars++;
    }
    b->bytes = (uint8_t)bytes;
    return 0;
}

static uint8_t create_block(fc_crtp *s, uint8_t id, const uint8_t *d, uint32_t n, uint32_t width) {
    if (find_block(s, id) != 0) {
        return FC_CRTP_EEXIST;
    }
    for (uint32_t i = 0; i < FC_CRTP_LOG_BLOCKS; i++) {
        fc_crtp_log_block *b = &s->blocks[i];
        if (!b->used) {
            memset(b, 0, sizeof(*b));
            b->id = id;
            uint8_t err = add_vars(b, d, n, width);
            if (err == 0) {
                b->used = 1;
            }
            return err;
        }
    }
    return FC_CRTP_ENOMEM;
}

static uint8_t start_block(fc_crtp *s, uint8_t id, uint32_t period_10ms) {
    fc_crtp_log_block *b = find_block(s, id);
    if (b == 0) {
        return FC_CRTP_ENOENT;
    }
    if (period_10ms == 0) {
        return FC_CRTP_EINVAL;
    }
    b->period_us = period_10ms * 10000u;
    b->next_us = s->now_us;
    b->started = 1;
    return 0;
}

static int settings_packet(fc_crtp *s, const uint8_t *d, uint32_t n) {
    if (n < 1) {
        return FC_ERR_INVALID;
    }
    uint8_t r[3] = {d[0], n >= 2 ? d[1] : 0, 0};
    const uint8_t id = r[1];
    fc_crtp_log_block *b;
    switch (d[0]) {
    case CMD_CREATE: case CMD_CREATE_V2:
        if (n < 2) return FC_ERR_INVALID;
        r[2] = create_block(s, id, d + 2, n - 2, d[0] == CMD_CREATE_V2 ? 2u : 1u);
        break;
    case CMD_APPEND: case CMD_APPEND_V2:
        if (n < 2) return FC_ERR_INVALID;
        b = find_block(s, id);
        r[2] = b == 0 ? FC_CRTP_ENOENT : add_vars(b, d + 2, n - 2, d[0] == CMD_APPEND_V2 ? 2u : 1u);
        break;
    case CMD_DELETE:
        if (n < 2) return FC_ERR_INVALID;
        b = find_block(s, id);
        if (b == 0) r[2] = FC_CRTP_ENOENT;
        else memset(b, 0, sizeof(*b));
        break;
    case CMD_START:
        if (n < 3) return FC_ERR_INVALID;
        r[2] = start_block(s, id, d[2]);
        break;
    case CMD_STOP:
        if (n < 2) return FC_ERR_INVALID;
        b = find_block(s, id);
        if (b == 0) r[2] = FC_CRTP_ENOENT;
        else b->started = 0;
        break;
    case CMD_RESET:
        memset(s->blocks, 0, sizeof(s->blocks));
        break;
    default:
        r[2] = FC_CRTP_ENOEXEC;
        break;
    }
    (void)fc_crtp_reply(s, FC_CRTP_PORT_LOG, CH_SETTINGS, r, 3);
    return FC_OK;
}

int fc_crtp_log_packet(fc_crtp *s, uint8_t channel, const uint8_t *d, uint32_t n) {
    if (channel == CH_TOC) {
        return toc_packet(s, d, n);
    }
    if (channel == CH_SETTINGS) {
        return settings_packet(s, d, n);
    }
    return FC_ERR_INVALID;
}

static uint32_t block_packet(fc_crtp *s, const fc_crtp_log_block *b, uint8_t *out) {
    fc_estimate e;
    fc_core_estimate(s->core, &e);
    uint32_t ms = (uint32_t)(s->now_us / 1000u);
    out[0] = (uint8_t)((FC_CRTP_PORT_LOG << 4) | 0x0C | CH_DATA);
    out[1] = b->id;
    out[2] = (uint8_t)ms;
    out[3] = (uint8_t)(ms >> 8);
    out[4] = (uint8_t)(ms >> 16);
    uint32_t at = 5;
    for (uint32_t i = 0; i < b->n_vars && i < FC_CRTP_LOG_BLOCK_BYTES; i++) {
        int is_int;
        int32_t iv = 0;
        float fv = value_of(s, b->var[i], &e, &is_int, &iv);
        if (at + type_size(b->fetch[i]) > FC_CRTP_MAX_PACKET) {
            break; /* cannot happen: add_vars bounds the bytes */
        }
        at += encode_value(b->fetch[i], is_int, iv, fv, out + at);
    }
    return at;
}

uint32_t fc_crtp_log_next(fc_crtp *s, uint64_t now_us, uint8_t *out, uint32_t cap) {
    if (cap < FC_CRTP_MAX_PACKET) {
        return 0;
    }
    for (uint32_t k = 0; k < FC_CRTP_LOG_BLOCKS; k++) {
        uint32_t i = (s->log_cursor + k) % FC_CRTP_LOG_BLOCKS;
        fc_crtp_log_block *b = &s->blocks[i];
        if (!b->used || !b->started || now_us < b->next_us) {
            continue;
        }
        b->next_us += b->period_us;
        if (b->next_us <= now_us) {
            b->next_us = now_us + b->period_us; /* fell behind: no burst */
        }
        s->log_cursor = (uint8_t)((i + 1u) % FC_CRTP_LOG_BLOCKS);
        return block_packet(s, b, out);
    }
    return 0;
}
