/* CRTP param service (fc_crtp.h): TOC v1/v2 with a CRC, read (channel 1: id, status,
 * value), write (channel 2: id, value; answered with the value now in effect, so a
 * refused write reads back unchanged), misc (channel 3: set by name, extended type,
 * default value; persistent storage is refused: there is no EEPROM behind it).
 * The names never change between builds (so a cached TOC stays right): stock names
 * where the Crazyflie has the same meaning, ours in groups fc and se3. */
#include "fc_crtp_ports.h"

#include <math.h>
#include <string.h>

#define CH_TOC 0
#define CH_READ 1
#define CH_WRITE 2
#define CH_MISC 3
#define MISC_SETBYNAME 0
#define MISC_EXT_V1 2
#define MISC_STORE 3
#define MISC_STATE 4
#define MISC_CLEAR 5
#define MISC_DEFAULT_V1 6
#define MISC_EXT_V2 7
#define MISC_DEFAULT_V2 8

/* param type ids (cflib ParamTocElement.types) and the read-only flag */
#define PT_U8 0x08
#define PT_U16 0x09
#define PT_FLOAT 0x06
#define PT_RO 0x40

enum {
    P_EN_HL, P_RESET_EST, P_ESTIMATOR, P_CONTROLLER, P_SENSORS, P_CAPACITY, P_LAND_SPEED,
    P_DEF_RESULT, P_DEF_RULE, P_KP, P_KV = P_KP + 3, P_KR = P_KV + 3, P_KW = P_KR + 3, P_COUNT = P_KW + 3
};

static const fc_crtp_toc_entry PARAM_TOC[P_COUNT] = {
    {"commander", "enHighLevel", PT_U8},
    {"kalman", "resetEstimation", PT_U8},
    {"stabilizer", "estimator", PT_U8},
    {"fc", "controller", PT_U8},
    {"fc", "sensors", PT_U8 | PT_RO},
    {"fc", "trajCapacity", PT_U16 | PT_RO},
    {"fc", "landSpeed", PT_FLOAT},
    {"fc", "defineResult", PT_U8 | PT_RO},
    {"fc", "defineRule", PT_U8 | PT_RO},
    {"se3", "kpX", PT_FLOAT}, {"se3", "kpY", PT_FLOAT}, {"se3", "kpZ", PT_FLOAT},
    {"se3", "kvX", PT_FLOAT}, {"se3", "kvY", PT_FLOAT}, {"se3", "kvZ", PT_FLOAT},
    {"se3", "krX", PT_FLOAT}, {"se3", "krY", PT_FLOAT}, {"se3", "krZ", PT_FLOAT},
    {"se3", "kwX", PT_FLOAT}, {"se3", "kwY", PT_FLOAT}, {"se3", "kwZ", PT_FLOAT},
};

#define GAIN_MAX 100.0f

uint16_t fc_crtp_param_toc_count(void) { return (uint16_t)P_COUNT; }

uint32_t fc_crtp_param_toc_crc(void) { return fc_crtp_toc_crc(PARAM_TOC, P_COUNT); }

static uint32_t value_size(uint32_t id) {
    switch (PARAM_TOC[id].type & 0x0Fu) {
    case PT_U8: return 1;
    case PT_U16: return 2;
    default: return 4;
    }
}

static float *gain_slot(fc_params *p, uint32_t id) {
    if (id >= P_KP && id < P_KV) return &p->se3_kp[id - P_KP];
    if (id >= P_KV && id < P_KR) return &p->se3_kv[id - P_KV];
    if (id >= P_KR && id < P_KW) return &p->se3_kr[id - P_KR];
    if (id >= P_KW && id < P_COUNT) return &p->se3_kw[id - P_KW];
    return 0;
}

static float gain_value(const fc_params *p, uint32_t id) {
    if (id >= P_KP && id < P_KV) return p->se3_kp[id - P_KP];
    if (id >= P_KV && id < P_KR) return p->se3_kv[id - P_KV];
    if (id >= P_KR && id < P_KW) return p->se3_kr[id - P_KR];
    if (id >= P_KW && id < P_COUNT) return p->se3_kw[id - P_KW];
    return 0.0f;
}

/* The value of param id from parameter set p (the live one or the defaults). */
static void value_bytes(const fc_crtp *s, const fc_params *p, uint32_t id, uint8_t *out) {
    int live = p == s->params;
    switch (id) {
    case P_EN_HL: out[0] = live ? s->en_high_level : 1u; return;
    case P_RESET_EST: out[0] = 0; return;
    case P_ESTIMATOR: out[0] = live ? s->estimator_param : (p->estimator == FC_ESTIMATOR_PERFECT ? 0u : 2u); return;
    case P_CONTROLLER: out[0] = (uint8_t)p->controller; return;
    case P_SENSORS: out[0] = s->sensor_set; return;
    case P_CAPACITY: fc_crtp_put_u16(out, (uint16_t)fc_core_trajectory_capacity()); return;
    case P_LAND_SPEED: fc_crtp_put_f32(out, p->land_speed); return;
    case P_DEF_RESULT: out[0] = live ? s->define_result : 0u; return;
    case P_DEF_RULE: out[0] = live ? s->define_rule : 0u; return;
    default: fc_crtp_put_f32(out, gain_value(p, id)); return;
    }
}

static int in_flight(const fc_crtp *s) { return fc_commander_flying(&s->core->commander); }

/* Applies a write if the value is acceptable (else the value stays). */
static void apply(fc_crtp *s, uint32_t id, const uint8_t *v) {
    fc_params *p = s->params;
    float f = 0.0f;
    if (value_size(id) == 4) {
        f = fc_crtp_get_f32(v);
    }
    switch (id) {
    case P_EN_HL:
        if (v[0] <= 1) s->en_high_level = v[0];
        return;
    case P_RESET_EST:
        if (v[0] == 1 && !in_flight(s)) {
            fc_estimate e;
            fc_core_estimate(s->core, &e);
            fc_core_set_initial_position(s->core, e.pos);
            fc_crtp_console(s, "estimate reset");
        }
        return;
    case P_ESTIMATOR: return; /* one estimator per build: only its own value stands */
    case P_CONTROLLER:
        if (v[0] <= 1 && !in_flight(s)) p->controller = (fc_controller_kind)v[0];
        return;
    case P_LAND_SPEED:
        if (isfinite(f) && f >= 0.05f && f <= 2.0f) p->land_speed = f;
        return;
    default:
        if (gain_slot(p, id) != 0 && isfinite(f) && f > 0.0f && f <= GAIN_MAX) *gain_slot(p, id) = f;
        return;
    }
}

static int toc_packet(fc_crtp *s, const uint8_t *d, uint32_t n) {
    uint8_t r[FC_CRTP_MAX_DATA];
    uint32_t m = fc_crtp_toc_answer(PARAM_TOC, P_COUNT, d, n, 0, 0, r);
    if (m == 0) {
        return FC_ERR_INVALID;
    }
    (void)fc_crtp_reply(s, FC_CRTP_PORT_PARAM, CH_TOC, r, m);
    return FC_OK;
}

static int read_packet(fc_crtp *s, const uint8_t *d, uint32_t n) {
    if (n != 2) {
        return FC_ERR_INVALID;
    }
    uint8_t r[3 + 4];
    uint32_t id = fc_crtp_get_u16(d);
    r[0] = d[0];
    r[1] = d[1];
    if (id >= P_COUNT) {
        r[2] = FC_CRTP_ENOENT;
        (void)fc_crtp_reply(s, FC_CRTP_PORT_PARAM, CH_READ, r, 3);
        return FC_OK;
    }
    r[2] = 0;
    value_bytes(s, s->params, id, r + 3);
    (void)fc_crtp_reply(s, FC_CRTP_PORT_PARAM, CH_READ, r, 3 + value_size(id));
    return FC_OK;
}

static int write_packet(fc_crtp *s, const uint8_t *d, uint32_t n) {
    if (n < 2) {
        return FC_ERR_INVALID;
    }
    uint32_t id = fc_crtp_get_u16(d);
    if (id >= P_COUNT || n != 2 + value_size(id)) {
        return FC_ERR_INVALID;
    }
    if ((PARAM_TOC[id].type & PT_RO) == 0) {
        apply(s, id, d + 2);
    }
    uint8_t r[2 + 4];
    r[0] = d[0];
    r[1] = d[1];
    value_bytes(s, s->params, id, r + 2);
    (void)fc_crtp_reply(s, FC_CRTP_PORT_PARAM, CH_WRITE, r, 2 + value_size(id));
    return FC_OK;
}

/* [0, group NUL name NUL, type, value]: answered [0, group NUL name NUL, error]. */
static int set_by_name(fc_crtp *s, const uint8_t *d, uint32_t n) {
    uint32_t g = 1;
    while (g < n && d[g] != 0) g++;
    uint32_t m = g + 1;
    while (m < n && d[m] != 0) m++;
    if (m + 1 >= n) {
        return FC_ERR_INVALID;
    }
    uint8_t err = FC_CRTP_ENOENT;
    for (uint32_t id = 0; id < P_COUNT; id++) {
        const fc_crtp_toc_entry *e = &PARAM_TOC[id];
        if (fc_crtp_name_len(e->group) != g - 1 || fc_crtp_name_len(e->name) != m - g - 1 ||
            memcmp(e->group, d + 1, g - 1) != 0 || memcmp(e->name, d + g + 1, m - g - 1) != 0) {
            continue;
        }
        if (d[m + 1] != (e->type & 0x0Fu) || n != m + 2 + value_size(id)) err = FC_CRTP_EINVAL;
        else if (e->type & PT_RO) err = FC_CRTP_EINVAL;
        else { apply(s, id, d + m + 2); err = 0; }
        break;
    }
    uint8_t r[FC_CRTP_MAX_DATA];
    memcpy(r, d, m + 1);
    r[m + 1] = err;
    (void)fc_crtp_reply(s, FC_CRTP_PORT_PARAM, CH_MISC, r, m + 2);
    return FC_OK;
}

static int misc_packet(fc_crtp *s, const uint8_t *d, uint32_t n) {
    if (n < 1) {
        return FC_ERR_INVALID;
    }
    if (d[0] == MISC_SETBYNAME) {
        return set_by_name(s, d, n);
    }
    if (n != 3) {
        return FC_ERR_INVALID;
    }
    uint32_t id = fc_crtp_get_u16(d + 1);
    uint8_t r[4 + 4] = {d[0], d[1], d[2], 0};
    uint32_t len = 4;
    if (id >= P_COUNT) {
        r[3] = FC_CRTP_ENOENT;
    } else if (d[0] == MISC_EXT_V2) {
        r[4] = 0; /* no extended type: nothing persistent */
        len = 5;
    } else if (d[0] == MISC_EXT_V1) {
        r[3] = 0;
    } else if (d[0] == MISC_DEFAULT_V2) {
        value_bytes(s, s->defaults, id, r + 4);
        len = 4 + value_size(id);
    } else if (d[0] == MISC_DEFAULT_V1) {
        value_bytes(s, s->defaults, id, r + 3);
        len = 3 + value_size(id);
    } else if (d[0] == MISC_STORE || d[0] == MISC_STATE || d[0] == MISC_CLEAR) {
        r[3] = FC_CRTP_ENOENT;
    } else {
        return FC_ERR_INVALID;
    }
    (void)fc_crtp_reply(s, FC_CRTP_PORT_PARAM, CH_MISC, r, len);
    return FC_OK;
}

int fc_crtp_param_packet(fc_crtp *s, uint8_t channel, const uint8_t *d, uint32_t n) {
    switch (channel) {
    case CH_TOC: return toc_packet(s, d, n);
    case CH_READ: return read_packet(s, d, n);
    case CH_WRITE: return write_packet(s, d, n);
    default: return misc_packet(s, d, n);
    }
}
