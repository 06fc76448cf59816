/* Smoothing filter (3.37)-(3.40), n = 5, Tustin. See fc_smooth.h.
 *
 * Internally the state is scaled, z_i = y^(i) / a^i, so that the companion matrix is
 * a times a matrix of binomial coefficients (well conditioned in float32):
 *   dz_i/dt = a z_(i+1) (i < 4),  dz_4/dt = a (u - sum_i C(5,i) z_i).
 * Thesis note: (3.39) writes F(s) with s^4..s^0 on G(s) but calls the outputs
 * x^(4)..x (3.40); both agree, the state realisation gives exactly these outputs. */
#include "fc_smooth.h"

#include <math.h>
#include <string.h>

#define N FC_SMOOTH_ORDER

static const float binom5[N] = {1.0f, 5.0f, 10.0f, 10.0f, 5.0f};

/* Solves M X = B in place for 5x5 M and `cols` right-hand sides (partial pivoting). */
static void solve5(float M[N][N], float B[N][N + 1], int cols) {
    for (int c = 0; c < N; c++) {
        int piv = c;
        for (int r = c + 1; r < N; r++) {
            if (fabsf(M[r][c]) > fabsf(M[piv][c])) {
                piv = r;
            }
        }
        if (piv != c) {
            for (int j = 0; j < N; j++) {
                float t = M[c][j];
                M[c][j] = M[piv][j];
                M[piv][j] = t;
            }
            for (int j = 0; j < cols; j++) {
                float t = B[c][j];
                B[c][j] = B[piv][j];
                B[piv][j] = t;
            }
        }
        float inv = 1.0f / M[c][c];
        for (int r = 0; r < N; r++) {
            if (r == c) {
                continue;
            }
            float f = M[r][c] * inv;
            for (int j = 0; j < N; j++) {
                M[r][j] -= f * M[c][j];
            }
            for (int j = 0; j < cols; j++) {
                B[r][j] -= f * B[c][j];
            }
        }
    }
    for (int r = 0; r < N; r++) {
        float inv = 1.0f / M[r][r];
        for (int j = 0; j < cols; j++) {
            B[r][j] *= inv;
        }
    }
}

void fc_smooth_init(fc_smooth *f, float a, float h) {
    memset(f, 0, sizeof(*f));
    if (!(a > 0.0f) || !(h > 0.0f)) {
        a = 7.5f; /* never reached with the named sets; keeps the filter stable */
        h = 0.02f;
    }
    f->a = a;
    f->h = h;
    f->h_us = (uint32_t)(h * 1.0e6f + 0.5f);
    /* Scaled continuous A (times h/2). */
    float Ah[N][N];
    memset(Ah, 0, sizeof(Ah));
    float ah2 = a * h * 0.5f;
    for (int i = 0; i < N - 1; i++) {
        Ah[i][i + 1] = ah2;
    }
    for (int j = 0; j < N; j++) {
        Ah[N - 1][j] = -ah2 * binom5[j];
    }
    float M[N][N];
    float rhs[N][N + 1];
    for (int i = 0; i < N; i++) {
        for (int j = 0; j < N; j++) {
            float id = i == j ? 1.0f : 0.0f;
            M[i][j] = id - Ah[i][j];
            rhs[i][j] = id + Ah[i][j];
        }
        rhs[i][N] = i == N - 1 ? ah2 : 0.0f; /* B h/2 (scaled B = a e_5) */
    }
    solve5(M, rhs, N + 1);
    for (int i = 0; i < N; i++) {
        for (int j = 0; j < N; j++) {
            f->ad[i][j] = rhs[i][j];
        }
        f->bd[i] = rhs[i][N];
    }
}

void fc_smooth_step_axis(const fc_smooth *f, float x[N], float u_prev, float u) {
    float nx[N];
    float us = u_prev + u;
    for (int i = 0; i < N; i++) {
        float s = f->bd[i] * us;
        for (int j = 0; j < N; j++) {
            s += f->ad[i][j] * x[j];
        }
        nx[i] = s;
    }
    memcpy(x, nx, sizeof(nx));
}

void fc_smooth_reset(fc_smooth *f, const fc_setpoint *sp, uint64_t now_us) {
    const float a = f->a;
    const float pos[4] = {sp->pos.x, sp->pos.y, sp->pos.z, sp->yaw};
    const float vel[4] = {sp->vel.x, sp->vel.y, sp->vel.z, sp->yaw_rate};
    const float acc[4] = {sp->acc.x, sp->acc.y, sp->acc.z, sp->yaw_acc};
    const float jerk[4] = {sp->jerk.x, sp->jerk.y, sp->jerk.z, 0.0f};
    const float snap[4] = {sp->snap.x, sp->snap.y, sp->snap.z, 0.0f};
    for (int k = 0; k < 4; k++) {
        f->x[k][0] = pos[k];
        f->x[k][1] = vel[k] / a;
        f->x[k][2] = acc[k] / (a * a);
        f->x[k][3] = jerk[k] / (a * a * a);
        f->x[k][4] = snap[k] / (a * a * a * a);
        f->u_prev[k] = pos[k];
    }
    f->t_us = now_us;
    f->initialised = 1;
}

/* Upper bound of filter steps per update; further lag restarts the time base. */
#define FC_SMOOTH_MAX_STEPS 64

void fc_smooth_update(fc_smooth *f, const float u[4], uint64_t now_us, fc_setpoint *out) {
    if (!f->initialised) {
        fc_setpoint s;
        memset(&s, 0, sizeof(s));
        s.pos = fc_vec3_make(u[0], u[1], u[2]);
        s.yaw = u[3];
        fc_smooth_reset(f, &s, now_us);
    }
    if (now_us < f->t_us) {
        f->t_us = now_us; /* time went backwards: hold */
    }
    int steps = 0;
    while (now_us - f->t_us >= f->h_us && steps < FC_SMOOTH_MAX_STEPS) {
        for (int k = 0; k < 4; k++) {
            fc_smooth_step_axis(f, f->x[k], f->u_prev[k], u[k]);
            f->u_prev[k] = u[k];
        }
        f->t_us += f->h_us;
        steps++;
    }
    if (now_us - f->t_us >= f->h_us) {
        f->t_us = now_us - (now_us - f->t_us) % f->h_us;
    }
    /* Between steps: Taylor series of the state over delta < h, with the fifth
     * derivative from the dynamics (scaled: z5 = u - sum C(5,i) z_i). */
    float dt = (float)(now_us - f->t_us) * 1.0e-6f;
    float ad = f->a * dt; /* in scaled units each derivative carries one a */
    float res[4][N];
    for (int k = 0; k < 4; k++) {
        float z[N + 1];
        float z5 = u[k];
        for (int i = 0; i < N; i++) {
            z[i] = f->x[k][i];
            z5 -= binom5[i] * z[i];
        }
        z[N] = z5;
        for (int i = 0; i < N; i++) {
            float s = 0.0f, term = 1.0f;
            for (int j = i; j <= N; j++) {
                s += z[j] * term;
                term *= ad / (float)(j - i + 1);
            }
            res[k][i] = s;
        }
    }
    const float a = f->a, a2 = a * a, a3 = a2 * a, a4 = a3 * a;
    out->pos = fc_vec3_make(res[0][0], res[1][0], res[2][0]);
    out->vel = fc_vec3_make(res[0][1] * a, res[1][1] * a, res[2][1] * a);
    out->acc = fc_vec3_make(res[0][2] * a2, res[1][2] * a2, res[2][2] * a2);
    out->jerk = fc_vec3_make(res[0][3] * a3, res[1][3] * a3, res[2][3] * a3);
    out->snap = fc_vec3_make(res[0][4] * a4, res[1][4] * a4, res[2][4] * a4);
    out->yaw = res[3][0];
    out->yaw_rate = res[3][1] * a;
    out->yaw_acc = res[3][2] * a2;
}
