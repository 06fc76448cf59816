/* Trajectory pieces: the checks of one piece and its evaluation, POLY7, cubic Bezier
 * (3.42)-(3.43), sinusoid (3.44), HOLD (fc_piece.h). */
#include "fc_piece.h"

#include <math.h>
#include <string.h>

int fc_setpoint_finite(const fc_setpoint *s) {
    const float v[] = {s->pos.x,  s->pos.y,  s->pos.z,  s->vel.x,  s->vel.y,    s->vel.z,
                       s->acc.x,  s->acc.y,  s->acc.z,  s->jerk.x, s->jerk.y,   s->jerk.z,
                       s->snap.x, s->snap.y, s->snap.z, s->yaw,    s->yaw_rate, s->yaw_acc};
    for (unsigned i = 0; i < sizeof(v) / sizeof(v[0]); i++) {
        if (!isfinite(v[i])) {
            return 0;
        }
    }
    return 1;
}

int fc_piece_valid(const fc_piece *p) {
    if (p == 0 || p->type > FC_PIECE_HOLD) {
        return 0;
    }
    if (!isfinite(p->duration) || !(p->duration > 0.0f) || p->duration > FC_PIECE_MAX_DURATION) {
        return 0;
    }
    /* Pieces shorter than the clock resolution cannot be played. */
    if (p->duration < 1.0e-6f) {
        return 0;
    }
    for (int a = 0; a < 4; a++) {
        for (int k = 0; k < FC_PIECE_COEFFS; k++) {
            if (!isfinite(p->c[a][k])) {
                return 0;
            }
        }
    }
    /* Finite coefficients can still overflow float32 when evaluated: check the ends
     * and the middle. */
    fc_setpoint s;
    const float ts[3] = {0.0f, 0.5f * p->duration, p->duration};
    for (int i = 0; i < 3; i++) {
        fc_piece_eval(p, ts[i], &s);
        if (!fc_setpoint_finite(&s)) {
            return 0;
        }
    }
    return 1;
}

/* Derivatives 0..nd of sum c[k] t^k, Horner on each derivative. */
static void poly_derivs(const float c[FC_PIECE_COEFFS], float t, int nd, float out[5]) {
    for (int d = 0; d <= nd; d++) {
        float acc = 0.0f;
        for (int k = FC_PIECE_COEFFS - 1; k >= d; k--) {
            /* falling factorial k (k-1) ... (k-d+1) */
            float f = 1.0f;
            for (int j = 0; j < d; j++) {
                f *= (float)(k - j);
            }
            acc = acc * t + f * c[k];
        }
        out[d] = acc;
    }
}

/* (A + B t) sin(w (t0 + t) + phi) + C, derivatives 0..nd. */
static void sinusoid_derivs(const float c[FC_PIECE_COEFFS], float t, int nd, float out[5]) {
    float A = c[0], B = c[1], C = c[2], t0 = c[3], w = c[4], phi = c[5];
    float th = w * (t0 + t) + phi;
    float s = sinf(th), co = cosf(th);
    float g = A + B * t;
    /* sin(th + n pi/2) for n = 0..4 */
    const float sn[5] = {s, co, -s, -co, s};
    float wn = 1.0f, wprev = 0.0f; /* w^n and w^(n-1) (w^0 = 1 also for w = 0) */
    for (int n = 0; n <= nd; n++) {
        /* Leibniz: f^(n) = g w^n sin(th + n pi/2) + n B w^(n-1) sin(th + (n-1) pi/2) */
        float v = g * wn * sn[n];
        if (n >= 1) {
            v += (float)n * B * wprev * sn[n - 1];
        }
        out[n] = v;
        wprev = wn;
        wn *= w;
    }
    out[0] += C;
}

void fc_piece_eval(const fc_piece *p, float t, fc_setpoint *out) {
    float d[4][5];
    memset(d, 0, sizeof(d));
    float T = p->duration;
    if (!(t > 0.0f)) {
        t = 0.0f;
    }
    if (t > T) {
        t = T;
    }
    switch (p->type) {
    case FC_PIECE_POLY7:
        for (int a = 0; a < 4; a++) {
            poly_derivs(p->c[a], t, a < 3 ? 4 : 2, d[a]);
        }
        break;
    case FC_PIECE_BEZIER3: {
        /* To the power basis in s = t/T, then in t: a_k / T^k. */
        float inv = 1.0f / T;
        for (int a = 0; a < 4; a++) {
            const float *b = p->c[a];
            float c[FC_PIECE_COEFFS] = {0};
            c[0] = b[0];
            c[1] = 3.0f * (b[1] - b[0]) * inv;
            c[2] = 3.0f * (b[0] - 2.0f * b[1] + b[2]) * inv * inv;
            c[3] = (b[3] - 3.0f * b[2] + 3.0f * b[1] - b[0]) * inv * inv * inv;
            poly_derivs(c, t, a < 3 ? 4 : 2, d[a]);
        }
        break;
    }
    case FC_PIECE_SINUSOID:
        for (int a = 0; a < 4; a++) {
            sinusoid_derivs(p->c[a], t, a < 3 ? 4 : 2, d[a]);
        }
        break;
    case FC_PIECE_HOLD:
    default:
        for (int a = 0; a < 4; a++) {
            d[a][0] = p->c[a][0];
        }
        break;
    }
    out->pos = fc_vec3_make(d[0][0], d[1][0], d[2][0]);
    out->vel = fc_vec3_make(d[0][1], d[1][1], d[2][1]);
    out->acc = fc_vec3_make(d[0][2], d[1][2], d[2][2]);
    out->jerk = fc_vec3_make(d[0][3], d[1][3], d[2][3]);
    out->snap = fc_vec3_make(d[0][4], d[1][4], d[2][4]);
    out->yaw = d[3][0];
    out->yaw_rate = d[3][1];
    out->yaw_acc = d[3][2];
}
