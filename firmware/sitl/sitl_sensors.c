/* Sensor models of the SITL (see sitl_sensors.h). */
#include "sitl_sensors.h"

#include <math.h>
#include <string.h>

static const double PI = 3.14159265358979323846;

/* Table 6.1: nominal anchor positions (m). */
static const double TABLE_6_1[6][3] = {
    {-1.5, -3.0, 3.0}, {-1.5, 0.0, 0.0}, {-1.5, 3.0, 3.0},
    {1.5, 3.0, 0.0},   {1.5, 0.0, 3.0},  {1.5, -3.0, 0.0},
};

static uint64_t splitmix(uint64_t *x) {
    uint64_t z = (*x += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
}

void sitl_rng_seed(sitl_rng *r, uint64_t seed) {
    r->s[0] = splitmix(&seed);
    r->s[1] = splitmix(&seed);
}

/* xorshift128+ */
static uint64_t next(sitl_rng *r) {
    uint64_t a = r->s[0];
    const uint64_t b = r->s[1];
    r->s[0] = b;
    a ^= a << 23;
    r->s[1] = a ^ b ^ (a >> 17) ^ (b >> 26);
    return r->s[1] + b;
}

double sitl_rng_uniform(sitl_rng *r) {
    return ((double)(next(r) >> 11) + 0.5) * (1.0 / 9007199254740992.0);
}

double sitl_rng_normal(sitl_rng *r) {
    double u1 = sitl_rng_uniform(r), u2 = sitl_rng_uniform(r);
    return sqrt(-2.0 * log(u1)) * cos(2.0 * PI * u2); /* Box-Muller */
}

int sitl_sensor_set_parse(const char *name) {
    static const char *names[] = {"perfect", "uwb-toa", "uwb-tdoa", "mocap", "flow-laser"};
    for (int i = 0; i < 5; i++) {
        if (strcmp(name, names[i]) == 0) return i;
    }
    return -1;
}

const char *sitl_sensor_set_name(sitl_sensor_set set) {
    switch (set) {
    case SITL_SENSORS_PERFECT: return "perfect";
    case SITL_SENSORS_UWB_TOA: return "uwb-toa";
    case SITL_SENSORS_UWB_TDOA: return "uwb-tdoa";
    case SITL_SENSORS_MOCAP: return "mocap";
    case SITL_SENSORS_FLOW_LASER: return "flow-laser";
    }
    return "unknown";
}

void sitl_sensors_init(sitl_sensors *s, sitl_sensor_set set, const fc_params *p, uint64_t seed) {
    memset(s, 0, sizeof(*s));
    s->set = set;
    sitl_rng_seed(&s->rng, seed);
    s->imu_hz = 1000.0;
    s->uwb_hz = 200.0;   /* ranges per second, all anchors together */
    s->mocap_hz = 100.0;
    s->laser_hz = 50.0;
    s->flow_hz = 100.0;
    /* BMI088-class IMU at 1 kHz: ~0.014 deg/s/sqrt(Hz) and ~175 ug/sqrt(Hz) over a
     * 500 Hz bandwidth. */
    s->gyro_sigma = 0.0055;
    s->acc_sigma = 0.04;
    for (int i = 0; i < 3; i++) {
        s->gyro_bias[i] = 0.002 * sitl_rng_normal(&s->rng);
        s->acc_bias[i] = 0.01 * sitl_rng_normal(&s->rng);
    }
    s->uwb_sigma = (double)p->uwb_sigma;   /* c sigma 0.08 m, 6.4 */
    s->tdoa_sigma = (double)p->tdoa_sigma;
    s->mocap_sigma = 0.001;                /* 1 mm */
    s->laser_sigma = (double)p->laser_sigma;
    s->laser_alpha = (double)p->laser_alpha;
    s->laser_fov = (double)p->laser_fov;
    s->laser_max = (double)p->laser_max;
    s->flow_sigma = (double)p->flow_sigma;
    s->flow_fov = (double)p->flow_fov;
    s->flow_npix = (double)p->flow_npix;
    s->n_anchors = 6;
    memcpy(s->anchors, TABLE_6_1, sizeof(TABLE_6_1));
}

void sitl_sense_imu(sitl_sensors *s, const sitl_body_params *bp, const sitl_body *b,
                    double gyro[3], double acc[3]) {
    double f[3];
    sitl_body_specific_force(bp, b, f);
    for (int i = 0; i < 3; i++) {
        gyro[i] = b->x[SITL_W + i] + s->gyro_bias[i] + s->gyro_sigma * sitl_rng_normal(&s->rng);
        acc[i] = f[i] + s->acc_bias[i] + s->acc_sigma * sitl_rng_normal(&s->rng);
    }
}

static double dist(const double *a, const double *b) {
    double dx = a[0] - b[0], dy = a[1] - b[1], dz = a[2] - b[2];
    return sqrt(dx * dx + dy * dy + dz * dz);
}

double sitl_sense_toa(sitl_sensors *s, const sitl_body *b, int *anchor) {
    int i = s->next_anchor;
    s->next_anchor = (i + 1) % s->n_anchors;
    *anchor = i;
    return dist(b->x + SITL_P, s->anchors[i]) + s->uwb_sigma * sitl_rng_normal(&s->rng);
}

double sitl_sense_tdoa(sitl_sensors *s, const sitl_body *b, int *anchor_a, int *anchor_b) {
    int i = s->next_anchor, j = (i + 1) % s->n_anchors;
    s->next_anchor = j;
    *anchor_a = i;
    *anchor_b = j;
    return dist(b->x + SITL_P, s->anchors[j]) - dist(b->x + SITL_P, s->anchors[i]) +
           s->tdoa_sigma * sitl_rng_normal(&s->rng);
}

void sitl_sense_mocap(sitl_sensors *s, const sitl_body *b, double pos[3]) {
    for (int i = 0; i < 3; i++) {
        pos[i] = b->x[SITL_P + i] + s->mocap_sigma * sitl_rng_normal(&s->rng);
    }
}

double sitl_sense_laser(sitl_sensors *s, const sitl_body *b) {
    double R[3][3];
    sitl_quat_to_mat(b->x + SITL_Q, R);
    double c = R[2][2]; /* z_B . z_I = cos(alpha) */
    if (c > 1.0) c = 1.0;
    if (c < -1.0) c = -1.0;
    double alpha = acos(c), half = 0.5 * s->laser_fov;
    double z = b->x[SITL_P + 2];
    double h = alpha < half ? z : z / cos(alpha - half); /* (6.53) */
    double sigma = s->laser_sigma * (1.0 + s->laser_alpha * h / s->laser_max);
    h += sigma * sitl_rng_normal(&s->rng);
    return h > 0.0 ? h : 1e-4; /* the sensor never reports a negative range */
}

int sitl_sense_flow(sitl_sensors *s, const sitl_body *b, double dt, double dn[2]) {
    double R[3][3];
    sitl_quat_to_mat(b->x + SITL_Q, R);
    double ca = R[2][2];
    double z = b->x[SITL_P + 2];
    if (ca < 0.5 || z < 0.01) {
        return 0;
    }
    const double *v = b->x + SITL_V, *w = b->x + SITL_W;
    double vbx = R[0][0] * v[0] + R[1][0] * v[1] + R[2][0] * v[2];
    double vby = R[0][1] * v[0] + R[1][1] * v[1] + R[2][1] * v[2];
    double k = s->flow_npix * dt / s->flow_fov; /* N dt / theta_p, (6.54)-(6.55) */
    dn[0] = k * (vbx * ca / z - w[1]) + s->flow_sigma * sitl_rng_normal(&s->rng);
    dn[1] = k * (vby * ca / z + w[0]) + s->flow_sigma * sitl_rng_normal(&s->rng);
    return 1;
}
