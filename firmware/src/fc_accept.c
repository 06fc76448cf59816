/* Acceptance of trajectories: what the vehicle can fly (fc_accept.h).
 *
 * Polynomial pieces (POLY7, the cubic Bezier (3.42)-(3.43) in the power basis) and the
 * sinusoid (3.44) are bounded on FC_ACCEPT_INTERVALS intervals each by the Taylor series
 * about the interval's midpoint with absolute values: for |t - tm| <= dt (half-width),
 *   |p^(k)(t)| <= sum_{j=0..7-k} |p^(k+j)(tm)| dt^j / j!   (+ a remainder for (3.44)),
 * exact for degree 7, so the bound holds over the whole piece, not only at samples. At
 * time scale s the played derivative k is s^k p^(k) and the interval lasts dt / s, so
 * the bound scales by s^k too. HOLD pieces are run through the discrete filter of
 * (3.39)-(3.40) exactly as fc_player steps it (held for duration / s of vehicle time:
 * the filter itself is not time-scaled), with the same Taylor bound of the filter state
 * between its steps. */
#include "fc_accept.h"

#include <math.h>
#include <string.h>

#include "fc_smooth.h"

#define NDER 8 /* derivatives 0..7 */

void fc_traj_limits_default(fc_traj_limits *l) {
    l->volume_min = fc_vec3_make(FC_LIMIT_VOLUME_MIN_X, FC_LIMIT_VOLUME_MIN_Y, FC_LIMIT_VOLUME_MIN_Z);
    l->volume_max = fc_vec3_make(FC_LIMIT_VOLUME_MAX_X, FC_LIMIT_VOLUME_MAX_Y, FC_LIMIT_VOLUME_MAX_Z);
    l->speed = FC_LIMIT_SPEED;
    l->acceleration = FC_LIMIT_ACCELERATION;
    l->jerk = FC_LIMIT_JERK;
    l->snap = FC_LIMIT_SNAP;
    l->yaw = FC_LIMIT_YAW;
    l->yaw_rate = FC_LIMIT_YAW_RATE;
    l->yaw_acceleration = FC_LIMIT_YAW_ACCELERATION;
    l->smooth_a = FC_ACCEPT_SMOOTH_A;
    l->smooth_h = FC_ACCEPT_SMOOTH_H;
}

static int positive(float v) { return isfinite(v) && v > 0.0f; }

static int box_ok(fc_vec3 lo, fc_vec3 hi) {
    return isfinite(lo.x) && isfinite(lo.y) && isfinite(lo.z) && isfinite(hi.x) &&
           isfinite(hi.y) && isfinite(hi.z) && lo.x < hi.x && lo.y < hi.y && lo.z < hi.z;
}

int fc_traj_limits_valid(const fc_traj_limits *l) {
    return l != 0 && box_ok(l->volume_min, l->volume_max) && positive(l->speed) &&
           positive(l->acceleration) && positive(l->jerk) && positive(l->snap) &&
           positive(l->yaw) && positive(l->yaw_rate) && positive(l->yaw_acceleration) &&
           positive(l->smooth_a) && l->smooth_h >= 1.0e-3f && l->smooth_h <= 1.0f;
}

const char *fc_traj_rule_name(int rule) {
    switch (rule) {
    case FC_RULE_NONE: return "none";
    case FC_RULE_BOUNDS: return "bounds";
    case FC_RULE_PIECE: return "piece";
    case FC_RULE_TOTAL_TIME: return "total_time";
    case FC_RULE_SCALE: return "scale";
    case FC_RULE_NONFINITE: return "nonfinite";
    case FC_RULE_VOLUME: return "volume";
    case FC_RULE_SPEED: return "speed";
    case FC_RULE_ACCELERATION: return "acceleration";
    case FC_RULE_JERK: return "jerk";
    case FC_RULE_SNAP: return "snap";
    case FC_RULE_YAW: return "yaw";
    case FC_RULE_YAW_RATE: return "yaw_rate";
    case FC_RULE_YAW_ACCELERATION: return "yaw_acceleration";
    default: return "unknown";
    }
}

static int refuse(fc_traj_refusal *why, int rule, int piece, int axis, float value, float limit,
                  float t, float scale) {
    if (why != 0) {
        why->rule = (uint8_t)rule;
        why->axis = (uint8_t)axis;
        why->piece = (int16_t)piece;
        why->value = value;
        why->limit = limit;
        why->t = t;
        why->scale = scale;
    }
    return rule == FC_RULE_BOUNDS ? FC_ERR_BOUNDS : FC_ERR_INVALID;
}

/* Bounds over one interval, in played time: position centre +- radius per axis (x, y,
 * z, yaw) and |derivative k| per axis (k = 1..4; yaw 1..2); acc: the signed acceleration
 * at the expansion point, whose |.| is the first term of der[.][2] (the thrust rule
 * shifts it by g). */
typedef struct {
    float centre[4], radius[4];
    float der[4][5];
    float acc[3];
} span;

static float norm3(const span *b, int k) {
    return sqrtf(b->der[0][k] * b->der[0][k] + b->der[1][k] * b->der[1][k] +
                 b->der[2][k] * b->der[2][k]);
}

/* The thrust rule: a bound of |a + g e_z| over the span, per axis the expansion point's
 * |a + g e_z| plus the Taylor remainder der - |a|. It replaced |a| <= 10 m/s^2, which no
 * flip can meet (upside down |a| = g + T/m, T >= T_min): facts.toml [acceptance]. */
static float thrust_bound(const span *b) {
    float s = 0.0f;
    for (int a = 0; a < 3; a++) {
        float g = a == 2 ? FC_ACCEPT_GRAVITY : 0.0f;
        float v = b->der[a][2] - fabsf(b->acc[a]) + fabsf(b->acc[a] + g);
        s += v * v;
    }
    return sqrtf(s);
}

/* Checks one span against the limits. Comparisons are written !(v <= limit) so that a
 * NaN fails them. */
static int check_span(const fc_traj_limits *L, const span *b, int piece, float t, float scale,
                      fc_traj_refusal *why) {
    const float lo[3] = {L->volume_min.x, L->volume_min.y, L->volume_min.z};
    const float hi[3] = {L->volume_max.x, L->volume_max.y, L->volume_max.z};
    for (int a = 0; a < 4; a++) {
        if (!isfinite(b->centre[a]) || !isfinite(b->radius[a])) {
            return refuse(why, FC_RULE_NONFINITE, piece, a, b->centre[a] + b->radius[a], 0.0f, t, scale);
        }
        for (int k = 1; k < 5; k++) {
            if (!isfinite(b->der[a][k])) {
                return refuse(why, FC_RULE_NONFINITE, piece, a, b->der[a][k], 0.0f, t, scale);
            }
        }
    }
    for (int a = 0; a < 3; a++) {
        float low = b->centre[a] - b->radius[a], high = b->centre[a] + b->radius[a];
        if (!(low >= lo[a])) {
            return refuse(why, FC_RULE_VOLUME, piece, a, low, lo[a], t, scale);
        }
        if (!(high <= hi[a])) {
            return refuse(why, FC_RULE_VOLUME, piece, a, high, hi[a], t, scale);
        }
    }
    const float lim[5] = {0.0f, L->speed, L->acceleration, L->jerk, L->snap};
    const int rule[5] = {0, FC_RULE_SPEED, FC_RULE_ACCELERATION, FC_RULE_JERK, FC_RULE_SNAP};
    for (int k = 1; k < 5; k++) {
        float v = k == 2 ? thrust_bound(b) : norm3(b, k);
        if (!(v <= lim[k])) {
            return refuse(why, rule[k], piece, 0, v, lim[k], t, scale);
        }
    }
    float yaw = fabsf(b->centre[3]) + b->radius[3];
    if (!(yaw <= L->yaw)) {
        return refuse(why, FC_RULE_YAW, piece, 3, yaw, L->yaw, t, scale);
    }
    if (!(b->der[3][1] <= L->yaw_rate)) {
        return refuse(why, FC_RULE_YAW_RATE, piece, 3, b->der[3][1], L->yaw_rate, t, scale);
    }
    if (!(b->der[3][2] <= L->yaw_acceleration)) {
        return refuse(why, FC_RULE_YAW_ACCELERATION, piece, 3, b->der[3][2], L->yaw_acceleration, t,
                      scale);
    }
    return FC_OK;
}

/* ---- polynomial and sinusoid pieces ---- */

/* Power-basis coefficients in local time of POLY7 and BEZIER3 (as fc_piece_eval). */
static void power_basis(const fc_piece *p, float c[4][FC_PIECE_COEFFS]) {
    if (p->type == FC_PIECE_POLY7) {
        memcpy(c, p->c, sizeof(p->c));
        return;
    }
    memset(c, 0, sizeof(float) * 4 * FC_PIECE_COEFFS);
    float inv = 1.0f / p->duration;
    for (int a = 0; a < 4; a++) {
        const float *b = p->c[a];
        c[a][0] = b[0];
        c[a][1] = 3.0f * (b[1] - b[0]) * inv;
        c[a][2] = 3.0f * (b[0] - 2.0f * b[1] + b[2]) * inv * inv;
        c[a][3] = (b[3] - 3.0f * b[2] + 3.0f * b[1] - b[0]) * inv * inv * inv;
    }
}

/* dc[d][k]: coefficient k of derivative d, c[k + d] (k + d)! / k!. */
static void derivative_coeffs(const float c[FC_PIECE_COEFFS], float dc[NDER][NDER]) {
    memset(dc, 0, sizeof(float) * NDER * NDER);
    for (int k = 0; k < NDER; k++) {
        dc[0][k] = c[k];
    }
    for (int d = 1; d < NDER; d++) {
        for (int k = 0; k + d < NDER; k++) {
            dc[d][k] = dc[d - 1][k + 1] * (float)(k + 1);
        }
    }
}

static void poly_at(const float dc[NDER][NDER], float t, float out[NDER]) {
    for (int d = 0; d < NDER; d++) {
        float acc = 0.0f;
        for (int k = NDER - 1 - d; k >= 0; k--) {
            acc = acc * t + dc[d][k];
        }
        out[d] = acc;
    }
}

/* (A + B t) sin(w (t0 + t) + phi) + C, (3.44): derivatives 0..7 by Leibniz. */
static void sinusoid_at(const float c[FC_PIECE_COEFFS], float t, float out[NDER]) {
    float A = c[0], B = c[1], C = c[2], t0 = c[3], w = c[4], phi = c[5];
    float th = w * (t0 + t) + phi;
    float s = sinf(th), co = cosf(th);
    const float sn[4] = {s, co, -s, -co}; /* sin(th + n pi/2) */
    float g = A + B * t, wn = 1.0f, wprev = 0.0f;
    for (int n = 0; n < NDER; n++) {
        float v = g * wn * sn[n % 4];
        if (n >= 1) {
            v += (float)n * B * wprev * sn[(n + 3) % 4];
        }
        out[n] = v;
        wprev = wn;
        wn *= w;
    }
    out[0] += C;
}

/* sup |f^(8)| of (3.44) on the piece: max|A + B t| |w|^8 + 8 |B| |w|^7. */
static float sinusoid_m8(const float c[FC_PIECE_COEFFS], float T) {
    float g = fmaxf(fabsf(c[0]), fabsf(c[0] + c[1] * T));
    float w = fabsf(c[4]), w7 = w * w * w * w * w * w * w;
    return g * w7 * w + 8.0f * fabsf(c[1]) * w7;
}

static const float inv_fact[NDER + 1] = {1.0f,         1.0f,          0.5f,
                                         1.0f / 6.0f,  1.0f / 24.0f,  1.0f / 120.0f,
                                         1.0f / 720.0f, 1.0f / 5040.0f, 1.0f / 40320.0f};

/* Span of one axis over [t - dt, t + dt] from its derivatives at the midpoint t (local
 * time), m8 the bound of the eighth derivative (0 for polynomials), scaled by s^k. The
 * bound exceeds the true maximum by about |p^(k+1)| dt + |p^(k+2)| dt^2 / 2. */
static void axis_span(const float d[NDER], float dt, float m8, float s, int nk, span *b, int a) {
    float dtp[NDER + 1];
    dtp[0] = 1.0f;
    for (int j = 1; j <= NDER; j++) {
        dtp[j] = dtp[j - 1] * dt;
    }
    float r = m8 * dtp[NDER] * inv_fact[NDER];
    for (int j = 1; j < NDER; j++) {
        r += fabsf(d[j]) * dtp[j] * inv_fact[j];
    }
    b->centre[a] = d[0];
    b->radius[a] = r;
    if (a < 3) {
        b->acc[a] = d[2] * s * s;
    }
    float sk = 1.0f;
    for (int k = 1; k < 5; k++) {
        sk *= s;
        if (k > nk) {
            b->der[a][k] = 0.0f;
            continue;
        }
        float v = m8 * dtp[NDER - k] * inv_fact[NDER - k];
        for (int j = k; j < NDER; j++) {
            v += fabsf(d[j]) * dtp[j - k] * inv_fact[j - k];
        }
        b->der[a][k] = v * sk;
    }
}

static int check_smooth_piece(const fc_traj_limits *L, const fc_piece *p, int index, float t0,
                              float scale, fc_traj_refusal *why) {
    float c[4][FC_PIECE_COEFFS];
    float dc[4][NDER][NDER];
    float m8[4] = {0.0f, 0.0f, 0.0f, 0.0f};
    /* expanded about each interval's midpoint: half-width dt */
    const float T = p->duration, dt = 0.5f * T / (float)FC_ACCEPT_INTERVALS;
    if (p->type == FC_PIECE_SINUSOID) {
        for (int a = 0; a < 4; a++) {
            m8[a] = sinusoid_m8(p->c[a], T);
        }
    } else {
        power_basis(p, c);
        for (int a = 0; a < 4; a++) {
            derivative_coeffs(c[a], dc[a]);
        }
    }
    for (int i = 0; i < FC_ACCEPT_INTERVALS; i++) {
        float t = T * ((float)i + 0.5f) / (float)FC_ACCEPT_INTERVALS;
        span b;
        for (int a = 0; a < 4; a++) {
            float d[NDER];
            if (p->type == FC_PIECE_SINUSOID) {
                sinusoid_at(p->c[a], t, d);
            } else {
                poly_at(dc[a], t, d);
            }
            axis_span(d, dt, m8[a], scale, a < 3 ? 4 : 2, &b, a);
        }
        int rc = check_span(L, &b, index, t0 + t / scale, scale, why);
        if (rc != FC_OK) {
            return rc;
        }
    }
    return FC_OK;
}

/* ---- HOLD pieces through the smoothing filter (3.39)-(3.40) ---- */

static const float binom5[FC_SMOOTH_ORDER] = {1.0f, 5.0f, 10.0f, 10.0f, 5.0f};

/* Span of the filter output between two steps (fc_smooth_update extends the scaled
 * state z by its Taylor series over dt < h, the fifth derivative from the dynamics). */
static void filter_span(const fc_smooth *f, const float taylor[FC_SMOOTH_ORDER + 1], const float u[4],
                        span *b) {
    for (int a = 0; a < 4; a++) {
        float z[FC_SMOOTH_ORDER + 1];
        float z5 = u[a];
        for (int i = 0; i < FC_SMOOTH_ORDER; i++) {
            z[i] = f->x[a][i];
            z5 -= binom5[i] * z[i];
        }
        z[FC_SMOOTH_ORDER] = z5;
        if (a < 3) {
            b->acc[a] = z[2] * f->a * f->a;
        }
        float ai = 1.0f;
        for (int i = 0; i < FC_SMOOTH_ORDER; i++) {
            float s = 0.0f;
            for (int j = i; j <= FC_SMOOTH_ORDER; j++) {
                s += fabsf(z[j]) * taylor[j - i];
            }
            if (i == 0) {
                b->centre[a] = z[0];
                b->radius[a] = s - fabsf(z[0]);
            } else {
                b->der[a][i] = s * ai;
            }
            ai *= f->a;
        }
    }
}

/* The player's time base: piece boundaries in played microseconds. Trajectory time is
 * tau = (elapsed q16) >> 16, so tau >= E from elapsed = ceil(E 2^16 / q16) on. */
static uint32_t scale_q16(float scale) {
    uint32_t q = (uint32_t)(scale * 65536.0f + 0.5f);
    return q == 0 ? 1u : q;
}

static uint64_t played_us(uint64_t tau_us, uint32_t q16) {
    return (tau_us * 65536u + q16 - 1u) / q16;
}

/* State of a run of HOLD pieces through the filter. */
typedef struct {
    fc_smooth f;
    uint64_t grid_us; /* played time of the last filter step (or of the reset) */
    float taylor[FC_SMOOTH_ORDER + 1]; /* (a h)^n / n! */
} hold_run;

static int check_hold_span(const fc_traj_limits *L, const hold_run *r, const float u[4], int index,
                           uint64_t at_us, float scale, fc_traj_refusal *why) {
    span b;
    filter_span(&r->f, r->taylor, u, &b);
    return check_span(L, &b, index, (float)at_us * 1.0e-6f, scale, why);
}

/* Plays HOLD piece `index`, active in played time [start_us, end_us) (last: the
 * commander's hover goes on converging to the same point after the end), as
 * fc_smooth_update steps it: one step at every grid point, input = the held point. */
static int check_hold_piece(const fc_traj_limits *L, hold_run *r, const fc_piece *p, int index,
                            uint64_t start_us, uint64_t end_us, int last, float scale,
                            fc_traj_refusal *why) {
    const float u[4] = {p->c[0][0], p->c[1][0], p->c[2][0], p->c[3][0]};
    /* the held point itself first: a clear refusal for a point outside the volume */
    span pt;
    memset(&pt, 0, sizeof(pt));
    for (int a = 0; a < 4; a++) {
        pt.centre[a] = u[a];
    }
    int rc = check_span(L, &pt, index, (float)start_us * 1.0e-6f, scale, why);
    if (rc != FC_OK) {
        return rc;
    }
    const uint64_t h = r->f.h_us;
    uint64_t first = r->grid_us + h;
    if (start_us > r->grid_us) {
        first = r->grid_us + h * ((start_us - r->grid_us + h - 1u) / h);
    }
    uint64_t steps = end_us > first ? (end_us - first + h - 1u) / h : 0u;
    if (last) {
        steps = FC_ACCEPT_SETTLE_STEPS;
    }
    /* the input switches between two steps: the span before the first step */
    rc = check_hold_span(L, r, u, index, start_us, scale, why);
    uint64_t n = steps < FC_ACCEPT_SETTLE_STEPS ? steps : FC_ACCEPT_SETTLE_STEPS;
    for (uint64_t k = 0; k < n && rc == FC_OK; k++) {
        for (int a = 0; a < 4; a++) {
            fc_smooth_step_axis(&r->f, r->f.x[a], r->f.u_prev[a], u[a]);
            r->f.u_prev[a] = u[a];
        }
        rc = check_hold_span(L, r, u, index, first + k * h, scale, why);
    }
    if (rc != FC_OK) {
        return rc;
    }
    if (steps > n) {
        /* settled: the response of every earlier step has decayed below 1e-5 */
        for (int a = 0; a < 4; a++) {
            memset(r->f.x[a], 0, sizeof(r->f.x[a]));
            r->f.x[a][0] = u[a];
            r->f.u_prev[a] = u[a];
        }
    }
    if (steps > 0) {
        r->grid_us = first + (steps - 1u) * h;
    }
    return FC_OK;
}

/* The setpoint the player hands on at the end of a non-HOLD piece (derivatives scaled):
 * a following HOLD starts its filter from it. */
static void end_setpoint(const fc_piece *p, float scale, fc_setpoint *s) {
    fc_piece_eval(p, p->duration, s);
    float s2 = scale * scale;
    s->vel = fc_vec3_scale(s->vel, scale);
    s->acc = fc_vec3_scale(s->acc, s2);
    s->jerk = fc_vec3_scale(s->jerk, s2 * scale);
    s->snap = fc_vec3_scale(s->snap, s2 * s2);
    s->yaw_rate *= scale;
    s->yaw_acc *= s2;
}

static int piece_basic_ok(const fc_piece *p) {
    if (p->type > FC_PIECE_HOLD || !isfinite(p->duration) || !(p->duration >= 1.0e-6f) ||
        p->duration > FC_PIECE_MAX_DURATION) {
        return 0;
    }
    for (int a = 0; a < 4; a++) {
        for (int k = 0; k < FC_PIECE_COEFFS; k++) {
            if (!isfinite(p->c[a][k])) {
                return 0;
            }
        }
    }
    return 1;
}

static uint32_t duration_us(float d) { return (uint32_t)(d * 1.0e6f + 0.5f); }

/* Type, duration, coefficients and the total time (as fc_traj_define computes it). */
static int check_structure(const fc_piece *pieces, uint32_t count, float scale,
                           fc_traj_refusal *why) {
    if (pieces == 0 || count == 0 || count > FC_TRAJ_CAPACITY) {
        return refuse(why, FC_RULE_BOUNDS, -1, 0, (float)count, (float)FC_TRAJ_CAPACITY, 0.0f, scale);
    }
    if (!isfinite(scale) || !(scale > 0.0f) || scale > FC_ACCEPT_SCALE_MAX) {
        return refuse(why, FC_RULE_SCALE, -1, 0, scale, FC_ACCEPT_SCALE_MAX, 0.0f, scale);
    }
    uint32_t total = 0;
    for (uint32_t i = 0; i < count; i++) {
        const fc_piece *p = &pieces[i];
        if (!piece_basic_ok(p)) {
            return refuse(why, FC_RULE_PIECE, (int)i, 0, p->duration, FC_PIECE_MAX_DURATION,
                          (float)total * 1.0e-6f / scale, scale);
        }
        uint32_t d = duration_us(p->duration);
        if (d == 0 || d > FC_TRAJ_MAX_TOTAL_US - total) {
            return refuse(why, FC_RULE_TOTAL_TIME, (int)i, 0, ((float)total + (float)d) * 1.0e-6f,
                          (float)FC_TRAJ_MAX_TOTAL_US * 1.0e-6f, (float)total * 1.0e-6f / scale, scale);
        }
        total += d;
    }
    return FC_OK;
}

int fc_traj_check_pieces(const fc_traj_limits *lim, const fc_piece *pieces, uint32_t count,
                         float scale, const fc_setpoint *initial, fc_traj_refusal *why) {
    if (why != 0) {
        memset(why, 0, sizeof(*why));
        why->piece = -1;
        why->scale = scale;
    }
    int rc = check_structure(pieces, count, scale, why);
    if (rc != FC_OK) {
        return rc;
    }
    const uint32_t q16 = scale_q16(scale);
    hold_run run;
    fc_smooth_init(&run.f, lim->smooth_a, lim->smooth_h);
    run.taylor[0] = 1.0f;
    for (int n = 1; n <= FC_SMOOTH_ORDER; n++) {
        run.taylor[n] = run.taylor[n - 1] * run.f.a * run.f.h / (float)n;
    }
    fc_setpoint s0;
    if (initial != 0) {
        s0 = *initial;
    } else { /* at rest on the first piece's start */
        fc_setpoint e;
        fc_piece_eval(&pieces[0], 0.0f, &e);
        memset(&s0, 0, sizeof(s0));
        s0.pos = e.pos;
        s0.yaw = e.yaw;
    }
    fc_smooth_reset(&run.f, &s0, 0);
    run.grid_us = 0;
    uint64_t tau_us = 0; /* trajectory time at the piece's start */
    for (uint32_t i = 0; i < count && rc == FC_OK; i++) {
        const fc_piece *p = &pieces[i];
        uint64_t tau_end = tau_us + duration_us(p->duration);
        uint64_t start = played_us(tau_us, q16), end = played_us(tau_end, q16);
        if (p->type == FC_PIECE_HOLD) {
            rc = check_hold_piece(lim, &run, p, (int)i, start, end, i + 1 == count, scale, why);
        } else {
            rc = check_smooth_piece(lim, p, (int)i, (float)start * 1.0e-6f, scale, why);
            fc_setpoint e;
            end_setpoint(p, scale, &e);
            fc_smooth_reset(&run.f, &e, 0);
            run.grid_us = end;
        }
        tau_us = tau_end;
    }
    return rc;
}
