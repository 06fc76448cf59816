/* The SITL's command line (sitl_options.h): options, parameter overrides, estimator
 * and sensor options, and the signing key. */
#define _GNU_SOURCE
#include <stdbool.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "sitl_vehicle.h"

void sitl_usage(void) {
    fprintf(stderr,
            "usage: sitl --id N --remote-port P [--port P] [--sensors perfect|uwb-toa|uwb-tdoa|"
            "mocap|flow-laser|flow-laser+uwb-toa|mocap-cameras] [--params crazyflie2|thesis] [--home X,Y,Z]\n"
            "            [--seed K] [--anchors X,Y,Z;...] [--key-file F] [--telemetry-hz H] [--clock-offset-us T] [--lockstep] [--volume B] "
            "[--free-run S]\n            [--battery-fraction F]\n");
}

/* --battery-fraction F (also --param battery_fraction=F): a number in [0, 1]. */
static int parse_fraction(const char *v, double *out) {
    char *end = 0;
    double f = strtod(v, &end);
    if (end == v || *end || !(f >= 0.0 && f <= 1.0)) {
        fprintf(stderr, "sitl: --battery-fraction wants a number in [0, 1], got %s\n", v);
        return -1;
    }
    *out = f;
    return 0;
}

int sitl_parse_args(sitl_options *o, int argc, char **argv) {
    memset(o, 0, sizeof(*o));
    o->id = 1;
    o->sensors = "perfect";
    o->params = "crazyflie2";
    o->telemetry_hz = 50.0;
    o->seed = 1;
    o->battery_fraction = 1.0;
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i];
        const char *v = i + 1 < argc ? argv[i + 1] : 0;
#define NEED()                                                                            \
    do {                                                                                  \
        if (!v) {                                                                         \
            fprintf(stderr, "sitl: %s needs a value\n", a);                               \
            return -1;                                                                    \
        }                                                                                 \
        i++;                                                                              \
    } while (0)
        if (!strcmp(a, "--id")) { NEED(); o->id = atoi(v); }
        else if (!strcmp(a, "--remote-port")) { NEED(); o->remote_port = atoi(v); }
        else if (!strcmp(a, "--port")) { NEED(); o->port = atoi(v); }
        else if (!strcmp(a, "--sensors")) { NEED(); o->sensors = v; }
        else if (!strcmp(a, "--params")) { NEED(); o->params = v; }
        else if (!strcmp(a, "--key-file")) { NEED(); o->key_file = v; }
        else if (!strcmp(a, "--seed")) { NEED(); o->seed = strtoull(v, 0, 10); }
        else if (!strcmp(a, "--telemetry-hz")) { NEED(); o->telemetry_hz = atof(v); }
        else if (!strcmp(a, "--clock-offset-us")) { NEED(); o->clock_offset_us = strtoull(v, 0, 10); }
        else if (!strcmp(a, "--free-run")) { NEED(); o->free_run_s = atof(v); }
        else if (!strcmp(a, "--rotor-tau")) { NEED(); o->rotor_tau = atof(v); }
        else if (!strcmp(a, "--rotor-model")) { NEED(); o->rotor_model = v; }
        else if (!strcmp(a, "--volume")) {
            NEED();
            double *b = o->volume;
            if (sscanf(v, "%lf,%lf,%lf,%lf,%lf,%lf", &b[0], &b[1], &b[2], &b[3], &b[4], &b[5]) != 6) {
                fprintf(stderr, "sitl: --volume wants XMIN,YMIN,ZMIN,XMAX,YMAX,ZMAX\n");
                return -1;
            }
            o->have_volume = 1;
        }
        else if (!strcmp(a, "--controller")) { NEED(); o->controller = v; }
        else if (!strcmp(a, "--anchors")) { NEED(); o->anchors = v; }
        else if (!strcmp(a, "--rotor-control")) { NEED(); o->rotor_control = v; }
        else if (!strcmp(a, "--sensor") || !strcmp(a, "--est-delay-ms") || !strcmp(a, "--gyro-bias") ||
                 !strcmp(a, "--attitude") || !strcmp(a, "--gate")) {
            /* estimator and sensor options, kept as NAME=V with the --param list */
            NEED();
            static char est_specs[16][96];
            static int n_est;
            if (n_est >= 16 || o->n_overrides >= 16) { fprintf(stderr, "sitl: too many options\n"); return -1; }
            const char *name = !strcmp(a, "--sensor") ? "sensor" : !strcmp(a, "--est-delay-ms") ? "est_delay_ms"
                             : !strcmp(a, "--gyro-bias") ? "gyro_bias" : !strcmp(a, "--attitude") ? "attitude" : "gate";
            snprintf(est_specs[n_est], sizeof(est_specs[0]), "%s=%s", name, v);
            o->param_overrides[o->n_overrides++] = est_specs[n_est++];
        }
        else if (!strcmp(a, "--param")) {
            NEED();
            if (o->n_overrides >= 16) { fprintf(stderr, "sitl: too many --param\n"); return -1; }
            o->param_overrides[o->n_overrides++] = v;
        }
        else if (!strcmp(a, "--battery-fraction")) { NEED(); if (parse_fraction(v, &o->battery_fraction)) return -1; }
        else if (!strcmp(a, "--lockstep")) { o->lockstep = 1; }
        else if (!strcmp(a, "--crtp-port")) { NEED(); o->crtp = 1; o->crtp_port = atoi(v); }
        else if (!strcmp(a, "--home")) {
            NEED();
            if (sscanf(v, "%lf,%lf,%lf", &o->home[0], &o->home[1], &o->home[2]) != 3) {
                fprintf(stderr, "sitl: --home wants X,Y,Z\n");
                return -1;
            }
        } else if (!strcmp(a, "--help") || !strcmp(a, "-h")) { sitl_usage(); exit(0); }
        else { fprintf(stderr, "sitl: unknown option %s\n", a); return -1; }
#undef NEED
    }
    if (o->crtp && (o->lockstep || o->free_run_s > 0.0 || o->crtp_port < 0 || o->crtp_port > 65535)) {
        fprintf(stderr, "sitl: --crtp-port wants a port 0..65535 and the wall clock\n");
        return -1;
    }
    if (o->id < 1 || o->id > 250) { fprintf(stderr, "sitl: --id must be 1..250\n"); return -1; }
    if (o->remote_port <= 0 && o->free_run_s <= 0.0) {
        fprintf(stderr, "sitl: --remote-port is required\n");
        return -1;
    }
    if (!(o->telemetry_hz > 0.0) || o->telemetry_hz > 1000.0) {
        fprintf(stderr, "sitl: --telemetry-hz must be in (0, 1000]\n");
        return -1;
    }
    return 0;
}

/* Estimator and sensor options (--sensor OPT, --est-delay-ms, --gyro-bias, --attitude,
 * --gate, or the same as --param NAME=V): applied once the core and sensors exist. */
int sitl_apply_est_option(sitl *s, const char *spec) {
    char err[160];
    const char *eq = strchr(spec, '=');
    if (!eq) return -1;
    size_t n = (size_t)(eq - spec);
    const char *v = eq + 1;
    fc_ekf_time *e = &s->core.est;
    if (n == 6 && !strncmp(spec, "sensor", 6)) { /* OPT[;OPT...] */
        char buf[256];
        snprintf(buf, sizeof(buf), "%s", v);
        char *save = 0;
        for (char *one = strtok_r(buf, ";", &save); one; one = strtok_r(0, ";", &save)) {
            if (sitl_sensors_option(&s->sens, one, err, (int)sizeof(err)) != 0) {
                fprintf(stderr, "sitl: --sensor %s\n", err);
                return -1;
            }
        }
        return 0;
    }
    double d = atof(v);
    if (n == 12 && !strncmp(spec, "est_delay_ms", 12) && d >= 0 && d <= FC_EKF_TIME_MAX_DELAY_US / 1000.0)
        return fc_core_set_estimator(&s->core, (uint32_t)(d * 1000.0 + 0.5), e->bias, e->attitude, s->core.ekf.gate_sigma);
    if (n == 9 && !strncmp(spec, "gyro_bias", 9) && (!strcmp(v, "none") || !strcmp(v, "madgwick")))
        return fc_core_set_estimator(&s->core, e->delay_us, strcmp(v, "none") ? FC_BIAS_MADGWICK : FC_BIAS_NONE,
                                     e->attitude, s->core.ekf.gate_sigma);
    if (n == 8 && !strncmp(spec, "attitude", 8) && (!strcmp(v, "ekf") || !strcmp(v, "madgwick")))
        return fc_core_set_estimator(&s->core, e->delay_us, e->bias,
                                     strcmp(v, "ekf") ? FC_ATTITUDE_MADGWICK : FC_ATTITUDE_EKF, s->core.ekf.gate_sigma);
    if (n == 4 && !strncmp(spec, "gate", 4) && d >= 0 && d <= 100)
        return fc_core_set_estimator(&s->core, e->delay_us, e->bias, e->attitude, (float)d);
    fprintf(stderr, "sitl: %s: est_delay_ms 0..%u, gyro_bias none|madgwick, attitude ekf|madgwick, gate 0..100\n",
            spec, FC_EKF_TIME_MAX_DELAY_US / 1000u);
    return -1;
}

int sitl_is_est_option(const char *spec) {
    static const char *const names[] = {"sensor=", "est_delay_ms=", "gyro_bias=", "attitude=", "gate="};
    for (int i = 0; i < 5; i++)
        if (!strncmp(spec, names[i], strlen(names[i]))) return 1;
    return 0;
}

static int set_floats(float *dst, int n, const char *val) {
    float v[3];
    int k = sscanf(val, "%f,%f,%f", &v[0], &v[1], &v[2]);
    if (k == 1) {
        for (int i = 0; i < n; i++) dst[i] = v[0];
        return 0;
    }
    if (k != n) return -1;
    for (int i = 0; i < n; i++) dst[i] = v[i];
    return 0;
}

/* The float parameters --param NAME=V[,V,V] sets: where each is in fc_params and how
 * many values it takes (one value sets every axis). */
typedef struct {
    const char *name;
    size_t offset;
    int count;
} float_tunable;

static const float_tunable float_tunables[] = {
    {"se3_kp", offsetof(fc_params, se3_kp), 3},
    {"se3_kv", offsetof(fc_params, se3_kv), 3},
    {"se3_kr", offsetof(fc_params, se3_kr), 3},
    {"se3_kw", offsetof(fc_params, se3_kw), 3},
    {"ekf_acc_noise", offsetof(fc_params, ekf_acc_noise), 1},
    {"ekf_gyro_noise", offsetof(fc_params, ekf_gyro_noise), 1},
};

static int apply_override(fc_params *p, const char *spec) {
    char name[32];
    const char *eq = strchr(spec, '=');
    if (!eq || (size_t)(eq - spec) >= sizeof(name)) return -1;
    memcpy(name, spec, (size_t)(eq - spec));
    name[eq - spec] = 0;
    const char *val = eq + 1;
    for (size_t i = 0; i < sizeof(float_tunables) / sizeof(float_tunables[0]); i++) {
        const float_tunable *t = &float_tunables[i];
        if (!strcmp(name, t->name)) return set_floats((float *)((char *)p + t->offset), t->count, val);
    }
    if (!strcmp(name, "lqr_k") || !strcmp(name, "lqri_k")) { /* 4 x 8 / 4 x 12, row-major */
        int lqri = name[3] == 'i', n = lqri ? 4 * FC_LQR_NE : 4 * FC_LQR_NX, got = 0;
        int rc = fc_lqr_parse_gains(val, lqri ? &p->lqri_k[0][0] : &p->lqr_k[0][0], n, &got);
        if (rc == FC_ERR_BOUNDS)
            fprintf(stderr, "sitl: --param %s wants %d numbers (row-major 4 x %d), got %d\n", name, n, n / 4, got);
        else if (rc != FC_OK)
            fprintf(stderr, "sitl: --param %s: entry %d is not a finite number within +-%g\n", name, got,
                    (double)FC_LQR_GAIN_MAX);
        return rc == FC_OK ? 0 : -1;
    }
    if (!strcmp(name, "rotor_control")) {
        int k = fc_rotor_control_parse(val);
        if (k < 0) return -1;
        p->rotor_control = (fc_rotor_control_kind)k;
        return 0;
    }
    return -1;
}

static int hexval(int c) {
    if (c >= '0' && c <= '9') return c - '0';
    if (c >= 'a' && c <= 'f') return c - 'a' + 10;
    if (c >= 'A' && c <= 'F') return c - 'A' + 10;
    return -1;
}

static bool accept_unsigned(const mavlink_status_t *status, uint32_t msgid) {
    (void)status;
    (void)msgid;
    return false; /* with a key set, every frame must be signed */
}

int sitl_setup_signing(sitl *s) {
    FILE *f = fopen(s->o.key_file, "r");
    if (!f) {
        fprintf(stderr, "sitl: cannot read key file %s\n", s->o.key_file);
        return -1;
    }
    char text[256];
    size_t n = fread(text, 1, sizeof(text) - 1, f);
    fclose(f);
    text[n] = 0;
    int k = 0;
    for (size_t i = 0; i < n && k < 64; i++) {
        if (hexval(text[i]) >= 0) {
            int v = hexval(text[i]);
            if (k % 2 == 0) s->signing.secret_key[k / 2] = (uint8_t)(v << 4);
            else s->signing.secret_key[k / 2] |= (uint8_t)v;
            k++;
        } else if (text[i] != '\n' && text[i] != '\r' && text[i] != ' ') {
            break;
        }
    }
    if (k != 64) {
        fprintf(stderr, "sitl: key file %s must hold 64 hex digits\n", s->o.key_file);
        return -1;
    }
    struct timespec ts;
    clock_gettime(CLOCK_REALTIME, &ts);
    /* MAVLink signing timestamp: 10 us units since 2015-01-01 00:00:00 UTC */
    uint64_t unix_us = (uint64_t)ts.tv_sec * 1000000ull + (uint64_t)ts.tv_nsec / 1000u;
    s->signing.timestamp = (unix_us - 1420070400ull * 1000000ull) / 10u;
    s->signing.link_id = 0;
    s->signing.flags = MAVLINK_SIGNING_FLAG_SIGN_OUTGOING;
    s->signing.accept_unsigned_callback = accept_unsigned;
    s->rx_status->signing = &s->signing;
    s->rx_status->signing_streams = &s->streams;
    s->signed_link = 1;
    return 0;
}

/* A copy of the named parameter set with NAME=V1[,V2,V3] overrides (controller gains
 * and estimator noise, for experiments) in s->param_set: the core reads it through
 * its pointer (g_sitl is in static storage). */
int sitl_configure_params(sitl *s) {
    const fc_params *named = fc_params_by_name(s->o.params);
    if (!named) {
        fprintf(stderr, "sitl: unknown --params %s\n", s->o.params);
        return 2;
    }
    s->param_set = *named;
    for (int i = 0; i < s->o.n_overrides; i++) {
        /* the SITL's own option through the ground's --param overrides (gcs.sitl) */
        if (!strncmp(s->o.param_overrides[i], "battery_fraction=", 17)) {
            if (parse_fraction(s->o.param_overrides[i] + 17, &s->o.battery_fraction)) return 2;
            continue;
        }
        if (sitl_is_est_option(s->o.param_overrides[i])) {
            if (s->n_est_options < 24) s->est_options[s->n_est_options++] = s->o.param_overrides[i];
            continue;
        }
        if (apply_override(&s->param_set, s->o.param_overrides[i]) != 0) {
            fprintf(stderr, "sitl: bad --param %s\n", s->o.param_overrides[i]);
            return 2;
        }
    }
    s->params = &s->param_set;
    if (s->o.controller && fc_controller_parse(s->o.controller) < 0) {
        fprintf(stderr, "sitl: unknown --controller %s (se3|pid|lqr|lqri)\n", s->o.controller);
        return 2;
    }
    if (s->o.controller) s->param_set.controller = (fc_controller_kind)fc_controller_parse(s->o.controller);
    if (s->o.rotor_control && fc_rotor_control_parse(s->o.rotor_control) < 0) {
        fprintf(stderr, "sitl: unknown --rotor-control %s (open-loop|pid|mrac)\n", s->o.rotor_control);
        return 2;
    }
    if (s->o.rotor_control)
        s->param_set.rotor_control = (fc_rotor_control_kind)fc_rotor_control_parse(s->o.rotor_control);
    return 0;
}

