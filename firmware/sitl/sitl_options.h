/* The SITL's command line: options, the parameter set with its overrides (--param,
 * --controller, --rotor-control), the estimator and sensor options applied after the
 * core's init, and the signing key file. */
#ifndef SITL_OPTIONS_H
#define SITL_OPTIONS_H

#include <stdint.h>

typedef struct {
    int id;
    int remote_port, port;
    const char *sensors, *params, *key_file;
    double home[3];
    uint64_t seed;
    double telemetry_hz;
    uint64_t clock_offset_us;
    int lockstep;
    double free_run_s;
    double rotor_tau;
    const char *rotor_model; /* --rotor-model dc|lag */
    double volume[6];        /* --volume: xmin,ymin,zmin,xmax,ymax,zmax (m) */
    int have_volume;
    const char *controller;  /* --controller se3|pid|lqr|lqri (NULL: the named set's) */
    const char *rotor_control; /* --rotor-control open-loop|pid|mrac (NULL: the set's) */
    const char *param_overrides[16];
    int n_overrides;
    int crtp, crtp_port; /* --crtp-port P: CRTP over UDP (sitl_crtp.h) */
    const char *anchors; /* --anchors X,Y,Z;...: the UWB anchors (NULL: Table 6.1) */
    double battery_fraction; /* --battery-fraction F: the charge at boot, 0..1 (1: full) */
} sitl_options;

struct sitl;

void sitl_usage(void);
/* 0, or -1 with the reason on stderr. */
int sitl_parse_args(sitl_options *o, int argc, char **argv);
/* The parameter set: the named one with the --param overrides, --controller and
 * --rotor-control (estimator options are kept for after the core's init), into
 * s->param_set. 0, or the exit status. */
int sitl_configure_params(struct sitl *s);
/* Whether a --param NAME=V is an estimator or sensor option (applied after init). */
int sitl_is_est_option(const char *spec);
/* One estimator or sensor option, once the core and sensors exist. 0 or -1. */
int sitl_apply_est_option(struct sitl *s, const char *spec);
/* --key-file: the 32-byte signing key as 64 hex digits; signs every frame and accepts
 * only signed ones. 0 or -1. */
int sitl_setup_signing(struct sitl *s);

#endif
