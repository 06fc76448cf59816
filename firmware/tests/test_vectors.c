/* Shared test vectors written by gcs.vectors (Python: gcs.trajectory, gcs.flatness,
 * gcs.model.rotors): the C core must agree to float32 tolerance, relative 1e-4 of each
 * value with a floor of 1e-4 of the column's RMS (for values that cross zero).
 * Directory: $FC_VECTORS, default build/vectors (make test-c writes it first).
 * Exits 77 (skipped) when the files are missing. Parameter set: as the files say
 * (crazyflie2). */
#include <stdlib.h>
#include <string.h>

#include "fc_flat.h"
#include "fc_power.h"
#include "fc_traj.h"
#include "harness.h"

#define MAXR 256
#define MAXC 40

typedef struct {
    int rows, cols;
    double v[MAXR][MAXC];
} block;

static char dir[512];
static int missing;

static FILE *open_vec(const char *name) {
    char path[700];
    snprintf(path, sizeof(path), "%s/%s", dir, name);
    FILE *f = fopen(path, "r");
    if (!f) {
        missing = 1;
    }
    return f;
}

/* Reads the next block called `name` (skipping comments). */
static int read_block(FILE *f, const char *name, block *b) {
    char line[256];
    for (;;) {
        long pos = ftell(f);
        if (!fgets(line, sizeof(line), f)) {
            return 0;
        }
        if (line[0] == '#' || line[0] == '\n') {
            continue;
        }
        char nm[64];
        int r, c;
        if (sscanf(line, "%63s %d %d", nm, &r, &c) == 3 && strcmp(nm, name) == 0) {
            if (r > MAXR || c > MAXC || r <= 0 || c <= 0) {
                return 0;
            }
            b->rows = r;
            b->cols = c;
            for (int i = 0; i < r; i++) {
                for (int j = 0; j < c; j++) {
                    if (fscanf(f, "%lf", &b->v[i][j]) != 1) {
                        return 0;
                    }
                }
            }
            return 1;
        }
        (void)pos;
    }
}

static double col_rms(const block *b, int c) {
    double s = 0;
    for (int i = 0; i < b->rows; i++) {
        s += b->v[i][c] * b->v[i][c];
    }
    return sqrt(s / b->rows);
}

static int compared, worst_col;
static double worst_rel;

static void agree(const block *b, int row, int col, double c_value) {
    double ref = b->v[row][col];
    double tol = 1e-4 * (fabs(ref) + col_rms(b, col));
    double rel = fabs(c_value - ref) / (fabs(ref) + col_rms(b, col) + 1e-300);
    if (rel > worst_rel) {
        worst_rel = rel;
        worst_col = col;
    }
    compared++;
    CHECK_NEAR(c_value, ref, tol);
}

static block B;

static void test_trajectory(void) {
    FILE *f = open_vec("traj_eval.txt");
    if (!f) {
        return;
    }
    static fc_traj_mem mem;
    fc_traj_init(&mem);
    CHECK(read_block(f, "pieces", &B));
    int K = B.rows;
    CHECK(K <= FC_TRAJ_CAPACITY && B.cols == 33);
    for (int k = 0; k < K && k < FC_TRAJ_CAPACITY; k++) {
        fc_piece p;
        memset(&p, 0, sizeof(p));
        p.type = FC_PIECE_POLY7;
        p.duration = (float)B.v[k][0];
        for (int a = 0; a < 4; a++) {
            for (int j = 0; j < 8; j++) {
                p.c[a][j] = (float)B.v[k][1 + 8 * a + j];
            }
        }
        CHECK(fc_traj_write(&mem, (uint32_t)k, &p, 1) == FC_OK);
    }
    /* The shared pieces are random polynomials that test evaluation, not flyable
     * trajectories (|a| reaches 26 m/s^2): open the acceptance limits for them
     * (acceptance has its own tests in test_traj.c and tests/link/test_acceptance.py). */
    fc_traj_limits wide;
    fc_traj_limits_default(&wide);
    wide.volume_min = fc_vec3_make(-1e6f, -1e6f, -1e6f);
    wide.volume_max = fc_vec3_make(1e6f, 1e6f, 1e6f);
    wide.speed = wide.acceleration = wide.jerk = wide.snap = 1e30f;
    wide.yaw = wide.yaw_rate = wide.yaw_acceleration = 1e30f;
    CHECK(fc_traj_set_limits(&mem, &wide) == FC_OK);
    CHECK(fc_traj_define(&mem, 0, (uint32_t)K) == FC_OK);
    CHECK(read_block(f, "samples", &B));
    fclose(f);
    int hint = 0;
    for (int i = 0; i < B.rows; i++) {
        uint64_t tau = (uint64_t)(B.v[i][0] * 1e6 + 0.5);
        float tl;
        int idx = fc_traj_locate(&mem, tau, hint, &tl);
        CHECK(idx >= 0);
        if (idx < 0) {
            continue;
        }
        hint = idx;
        /* local time from the reference's own piece starts (double), as the vectors */
        double start = 0;
        for (int k = 0; k < idx; k++) {
            start += (double)mem.pieces[k].duration;
        }
        double tloc = B.v[i][0] - start;
        if (tloc > mem.pieces[idx].duration) {
            tloc = mem.pieces[idx].duration;
        }
        fc_setpoint s;
        fc_piece_eval(fc_traj_piece(&mem, idx), (float)tloc, &s);
        const fc_vec3 *d[5] = {&s.pos, &s.vel, &s.acc, &s.jerk, &s.snap};
        for (int k = 0; k < 5; k++) {
            agree(&B, i, 1 + 3 * k, d[k]->x);
            agree(&B, i, 2 + 3 * k, d[k]->y);
            agree(&B, i, 3 + 3 * k, d[k]->z);
        }
        agree(&B, i, 16, s.yaw);
        agree(&B, i, 17, s.yaw_rate);
        agree(&B, i, 18, s.yaw_acc);
    }
}

static void test_flatness(void) {
    FILE *f = open_vec("flatness.txt");
    if (!f) {
        return;
    }
    CHECK(read_block(f, "samples", &B));
    fclose(f);
    CHECK(B.cols == 34);
    const fc_params *p = fc_params_crazyflie2();
    for (int i = 0; i < B.rows; i++) {
        const double *r = B.v[i];
        fc_setpoint s;
        memset(&s, 0, sizeof(s));
        s.acc = fc_vec3_make((float)r[0], (float)r[1], (float)r[2]);
        s.jerk = fc_vec3_make((float)r[3], (float)r[4], (float)r[5]);
        s.snap = fc_vec3_make((float)r[6], (float)r[7], (float)r[8]);
        s.yaw = (float)r[9];
        s.yaw_rate = (float)r[10];
        s.yaw_acc = (float)r[11];
        fc_flat out;
        CHECK(fc_flatness(p, &s, &out));
        agree(&B, i, 12, out.thrust);
        double dot = out.q.w * r[13] + out.q.x * r[14] + out.q.y * r[15] + out.q.z * r[16];
        double sg = dot < 0 ? -1.0 : 1.0;
        agree(&B, i, 13, sg * out.q.w);
        agree(&B, i, 14, sg * out.q.x);
        agree(&B, i, 15, sg * out.q.y);
        agree(&B, i, 16, sg * out.q.z);
        agree(&B, i, 17, out.omega.x);
        agree(&B, i, 18, out.omega.y);
        agree(&B, i, 19, out.omega.z);
        agree(&B, i, 20, out.alpha.x);
        agree(&B, i, 21, out.alpha.y);
        agree(&B, i, 22, out.alpha.z);
        agree(&B, i, 23, out.torque.x);
        agree(&B, i, 24, out.torque.y);
        agree(&B, i, 25, out.torque.z);
        fc_motors m;
        fc_power_distribute(p, out.thrust, out.torque, &m);
        for (int k = 0; k < 4; k++) {
            agree(&B, i, 26 + k, m.omega[k]);
            agree(&B, i, 30 + k, m.pwm[k]);
        }
    }
}

static void test_power(void) {
    FILE *f = open_vec("power.txt");
    if (!f) {
        return;
    }
    const char *names[2] = {"x", "plus"};
    for (int c = 0; c < 2; c++) {
        CHECK(read_block(f, names[c], &B));
        fc_params p = *fc_params_crazyflie2();
        p.rotors = c == 0 ? FC_ROTORS_X : FC_ROTORS_PLUS;
        for (int i = 0; i < B.rows; i++) {
            fc_motors m;
            fc_power_distribute(&p, (float)B.v[i][0],
                                fc_vec3_make((float)B.v[i][1], (float)B.v[i][2], (float)B.v[i][3]), &m);
            for (int k = 0; k < 4; k++) {
                agree(&B, i, 4 + k, m.omega[k]);
                agree(&B, i, 8 + k, m.pwm[k]);
            }
        }
    }
    fclose(f);
}

static void summary(void) {
    printf("vectors: %d values compared, worst relative error %.3g (column %d)\n", compared, worst_rel,
           worst_col);
    CHECK(compared > 1000);
}

int main(void) {
    const char *d = getenv("FC_VECTORS");
    snprintf(dir, sizeof(dir), "%s", d && *d ? d : "build/vectors");
    FILE *probe = open_vec("traj_eval.txt");
    if (!probe) {
        printf("vectors: %s/traj_eval.txt missing (run: python -m gcs.vectors %s): skipped\n", dir, dir);
        return 77;
    }
    fclose(probe);
    const harness_test_fn tests[] = {test_trajectory, test_flatness, test_power, summary};
    const char *names[] = {"test_trajectory", "test_flatness", "test_power", "summary"};
    return harness_run("vectors", tests, names, 4);
}
