/* Simulated sensors: models, noise and bias at realistic rates, chosen per vehicle.
 *
 *   IMU        1 kHz: gyro w + b_g + n, accelerometer R^T (a + g e3) + b_a + n.
 *   UWB TOA    (6.38) with synchronised clocks (the SDS-TWR protocol removes the
 *              offsets, Appendix C.2): d_i = |p - p_i| + n, c sigma = 0.08 m, anchors
 *              of Table 6.1, round robin.
 *   UWB TDOA   (6.40) with Theta_i = Theta_j: d_ij = |p - p_j| - |p - p_i| + n for
 *              consecutive anchor pairs.
 *   mocap      position + n, sigma 1 mm, 100 Hz.
 *   laser      (6.53) cone model over the floor z = 0, noise sigma_h (1 + alpha_h h /
 *              h_max) (6.64, as the core reads it), gated to 0 < h < h_max by the core.
 *   flow       (6.58) pixel counts over dt from the body velocity, height and rates
 *              (signs as derived in fc_ekf_flow.c), noise sigma_flow per count.
 *   perfect    the true state handed to the core (fc_core_set_true_state).
 * The generators here produce the samples; sitl_main feeds them to the core. */
#ifndef SITL_SENSORS_H
#define SITL_SENSORS_H

#include <stdint.h>

#include "fc_params.h"
#include "sitl_physics.h"

typedef enum {
    SITL_SENSORS_PERFECT = 0,
    SITL_SENSORS_UWB_TOA = 1,
    SITL_SENSORS_UWB_TDOA = 2,
    SITL_SENSORS_MOCAP = 3,
    SITL_SENSORS_FLOW_LASER = 4
} sitl_sensor_set;

#define SITL_MAX_ANCHORS 8

typedef struct {
    uint64_t s[2];
} sitl_rng;

void sitl_rng_seed(sitl_rng *r, uint64_t seed);
double sitl_rng_uniform(sitl_rng *r);  /* (0, 1) */
double sitl_rng_normal(sitl_rng *r);   /* N(0, 1) */

typedef struct {
    sitl_sensor_set set;
    sitl_rng rng;
    /* rates (Hz) */
    double imu_hz, uwb_hz, mocap_hz, laser_hz, flow_hz;
    /* noise */
    double gyro_sigma, acc_sigma;   /* per sample */
    double gyro_bias[3], acc_bias[3];
    double uwb_sigma, tdoa_sigma, mocap_sigma;
    double laser_sigma, laser_alpha, laser_fov, laser_max;
    double flow_sigma, flow_fov, flow_npix;
    int n_anchors;
    double anchors[SITL_MAX_ANCHORS][3];
    int next_anchor;
} sitl_sensors;

/* Defaults: noise levels from the core's parameter set (the thesis values), biases
 * drawn once from the seed. */
void sitl_sensors_init(sitl_sensors *s, sitl_sensor_set set, const fc_params *p, uint64_t seed);
/* Parses "perfect", "uwb-toa", "uwb-tdoa", "mocap", "flow-laser"; -1 when unknown. */
int sitl_sensor_set_parse(const char *name);
const char *sitl_sensor_set_name(sitl_sensor_set set);

void sitl_sense_imu(sitl_sensors *s, const sitl_body_params *bp, const sitl_body *b,
                    double gyro[3], double acc[3]);
/* Next anchor of the round robin and its range. */
double sitl_sense_toa(sitl_sensors *s, const sitl_body *b, int *anchor);
/* TDOA between anchors a and b = a + 1 (mod n): |p - p_b| - |p - p_a| + noise. */
double sitl_sense_tdoa(sitl_sensors *s, const sitl_body *b, int *anchor_a, int *anchor_b);
void sitl_sense_mocap(sitl_sensors *s, const sitl_body *b, double pos[3]);
/* Laser range (6.53) (+ noise); NaN-free, may be outside the valid range. */
double sitl_sense_laser(sitl_sensors *s, const sitl_body *b);
/* Flow counts (6.58) over dt. Returns 0 when the camera does not see the floor. */
int sitl_sense_flow(sitl_sensors *s, const sitl_body *b, double dt, double dn[2]);

#endif
