/* Named parameter sets for the flight core. Every physical constant, gain and noise
 * level the core uses lives here; code never carries literals of its own. The vehicle's
 * numbers the ground shares (rigid body, rotors, motor, rotor control, LQR) come from
 * firmware/shared/facts.toml ([params.vehicles.*], generated into fc_shared.h).
 * Sources: docs/THESIS.md ("Parameters"). */
#ifndef FC_PARAMS_H
#define FC_PARAMS_H

#include <stdint.h>

#include "fc_mrac.h"
#include "fc_shared.h"
#include "fc_rls.h"

typedef enum { FC_ROTORS_X = 0, FC_ROTORS_PLUS = 1 } fc_rotor_config;
/* SE(3) (5.13)-(5.21), Tait-Bryan PID (5.4)-(5.5), Tait-Bryan LQR and LQR with integral
 * states and conditional anti-windup (5.6)-(5.11) (fc_lqr.h). */
typedef enum { /* values and names shared with the ground: firmware/shared/facts.toml */
    FC_CONTROLLER_SE3 = FC_SHARED_CONTROLLER_SE3,
    FC_CONTROLLER_PID = FC_SHARED_CONTROLLER_PID,
    FC_CONTROLLER_LQR = FC_SHARED_CONTROLLER_LQR,
    FC_CONTROLLER_LQRI = FC_SHARED_CONTROLLER_LQRI
} fc_controller_kind;
/* Rotor-speed control (4.1)-(4.2): open loop (the static map with the model-following
 * correction, the stock vehicle), or closed on measured rotor speeds by the set-point
 * weighted PID (B.1)-(B.3) or the MIT-rule MRAC (4.4), per rotor (fc_rotor_ctrl.h). */
typedef enum {
    FC_ROTOR_OPEN_LOOP = FC_SHARED_ROTOR_CONTROL_OPEN_LOOP,
    FC_ROTOR_PID = FC_SHARED_ROTOR_CONTROL_PID,
    FC_ROTOR_MRAC = FC_SHARED_ROTOR_CONTROL_MRAC
} fc_rotor_control_kind;
/* EKF: the estimator fuses the sensors; PERFECT: the controller uses the state given to
 * fc_core_set_true_state ("perfect sensors", for controller tests). */
typedef enum { FC_ESTIMATOR_EKF = 0, FC_ESTIMATOR_PERFECT = 1 } fc_estimator_kind;

/* Set-point weighted PID with conditional anti-windup, (B.1)-(B.3).
 * ti <= 0 disables the integral part, td <= 0 the derivative part. */
typedef struct {
    float k, ti, td, n, gamma, beta, u_min, u_max;
} fc_pid_gains;
/* The u bound of a PID whose output is not limited ("-" in Tables 4.1 and 5.1). */
#define FC_PID_NO_LIMIT 1.0e9f

/* Brushed DC rotor (2.41)-(2.47) with the direction-dependent inertia J+/J- (2.44),
 * Table A.2 (units as identified in the thesis), driven by U = d * battery voltage
 * through the static correction of sitl_physics.h (Table A.1 reconciled with A.2). */
typedef struct {
    float R, J_plus, J_minus, b, Kt, Ke, L;
    float u_nom; /* V, the PWM amplitude of 2.3 (a full battery, as in Table A.1) */
} fc_dc_motor;

typedef struct {
    const char *name;

    /* Rigid body and rotors: (2.7)-(2.11), (A.2), (A.4), 4.2. */
    float mass;          /* kg */
    float gravity;       /* m/s^2, magnitude; world gravity is -gravity z */
    float inertia[3];    /* kg m^2, diagonal of I_B (body principal axes) */
    float arm;           /* m, centre to rotor axis */
    float drag[3];       /* kg/s, body drag D_B of (2.13), diagonal (gcs.model placeholder) */
    float k_thrust;      /* N/(rad/s)^2 per rotor, f_i = k Omega_i^2 */
    float b_torque;      /* N m/(rad/s)^2 per rotor, tau_Mi = b Omega_i^2 */
    fc_rotor_config rotors;
    float omega_min, omega_max; /* rad/s, S_Omega */
    /* Duty cycle to total thrust of the four rotors, T(d) = c1 d + c2 d^2 (Table A.1). */
    float pwm_c1, pwm_c2;
    fc_dc_motor motor;   /* Table A.2 */
    /* Open-loop rotor control with the model-following correction (fc_rotor_ctrl.h):
     * the designed rotor response; rotor_wn <= 0: the static map (4.1) alone. */
    float rotor_wn, rotor_zeta; /* rad/s, - */
    /* Closed-loop rotor control on measured speeds (4.2), every rotor_ctrl_ticks ticks
     * (2 at 1 kHz: h = 0.002 s of Tables 4.1-4.2): PID of Table 4.1 (rad/s to V; the
     * output bounds are clipped to the actuator's [0, U(d = 1)]), MRAC of Table 4.2. */
    fc_rotor_control_kind rotor_control;
    uint32_t rotor_ctrl_ticks;
    fc_pid_gains pid_rotor;
    fc_mrac_params mrac_rotor;
    /* Online estimation of H_{U->I} (4.8)-(4.13) per rotor from measured currents, at
     * the rotor-control rate; Table 4.4 (c1 > 0: constant trace; delta <= 0: off). */
    fc_rls_params rls_rotor;

    /* Saturations (5.2)-(5.3). */
    float sat_eps;       /* epsilon in (0, 1/2) */
    int sat_n;           /* n of sin^(2n)(alpha) */
    /* S_tau follows from eps, the rotor range, k, l and b (fc_sat_torque_limits). */

    /* Geometric SE(3) controller (5.13)-(5.21), diagonal gains, real-vehicle tuning 5.3. */
    float se3_kp[3], se3_kv[3], se3_kr[3], se3_kw[3];

    /* Tait-Bryan PID (5.4)-(5.5) and position loop (5.12), Table 5.1. */
    fc_pid_gains pid_thrust, pid_torque, pid_x, pid_y;

    /* Tait-Bryan LQR (5.6)-(5.11), x = [z, z_dot, eta, eta_dot], u = [T, tau]:
     * u = u_r + K (x_r - x) (B.16); LQRi on [x_r - x, x_i] with x_i of (5.9). Gains by
     * gcs.model.lqr (scipy's DARE on (A.62) discretised at tick_us, costs "dc-rotors")
     * or uploaded (SITL --param lqr_k=..., fc_lqr_parse_gains); the cost diagonals
     * are kept for the on-board recursion (B.19)-(B.20) (fc_lqr_riccati_step). */
    float lqr_k[4][8];
    float lqri_k[4][12];
    float lqr_q[8], lqri_q[12], lqr_r[4];

    /* Smoothing filter (3.37)-(3.40): order 5 (fixed), pole a, step h. */
    float smooth_a, smooth_h;

    /* Madgwick AHRS with gyro bias (6.5)-(6.14). */
    float madgwick_beta, madgwick_zeta;

    /* EKF process noise (continuous-time densities) and covariance bounds. */
    float ekf_acc_noise;   /* m/s^2 / sqrt(Hz) */
    float ekf_gyro_noise;  /* rad/s / sqrt(Hz) */
    float ekf_p0_pos, ekf_p0_vel, ekf_p0_att; /* initial standard deviations */
    float ekf_var_max_pos, ekf_var_max_vel, ekf_var_max_att; /* reset above these */
    float ekf_var_min;     /* diagonal floor */

    /* Sensors (6.4), (6.5). */
    float uwb_sigma;       /* m, c*sigma of a TOA range */
    float tdoa_sigma;      /* m, of a TDOA range difference */
    float mocap_sigma;     /* m */
    float laser_sigma, laser_alpha, laser_fov; /* m, -, rad (full cone angle) */
    float laser_max;       /* m, gate 0 < h < laser_max */
    float flow_sigma, flow_alpha;  /* px/s, - */
    float flow_fov;        /* rad, full field of view of the flow sensor */
    float flow_npix;       /* pixels across the field of view */
    float flow_max;        /* px, gate 0 < |dn| < flow_max */

    /* Commander. */
    float takeoff_height_default; /* m */
    float land_speed;      /* m/s */
    float land_min_duration; /* s */
    float landed_height;   /* m above the takeoff point counted as landed */
    uint32_t link_timeout_us;      /* heartbeat silence before hover */
    uint32_t link_land_timeout_us; /* further silence before landing */
    uint32_t tick_us;      /* controller period, 1000 us (1 kHz) */

    fc_controller_kind controller;
    fc_estimator_kind estimator;
} fc_params;

/* Crazyflie 2.x: thesis values with the published inertia and b = 0.006 k. */
const fc_params *fc_params_crazyflie2(void);
/* The thesis's own set: as crazyflie2 but b = 1e-9 (A.4). */
const fc_params *fc_params_thesis(void);
/* Named SE(3) gain sets (the same gain on every axis), selected by name: "dc-rotors"
 * (the default of both parameter sets), "thesis-5.3" (5.3's gains, Kw per deg/s: a
 * thesis erratum), "lag-15ms". Values, sources and margins: firmware/shared/facts.toml
 * ([[params.gain_sets]]), generated into fc_shared.h (FC_SHARED_GAIN_SETS). */
typedef struct {
    const char *name;
    float kp, kv, kr, kw;
} fc_gain_set;
/* Writes the named set into p's SE(3) gains; -1 when unknown. */
int fc_params_apply_gains(fc_params *p, const char *name);
/* Controller by name ("se3", "pid", "lqr", "lqri"); -1 when unknown. */
int fc_controller_parse(const char *name);
/* Rotor control by name ("open-loop", "pid", "mrac"); -1 when unknown. */
int fc_rotor_control_parse(const char *name);
const char *fc_rotor_control_name(fc_rotor_control_kind kind);
/* The controller's name. */
const char *fc_controller_name(fc_controller_kind kind);
/* By name ("crazyflie2", "thesis"); NULL when unknown. */
const fc_params *fc_params_by_name(const char *name);

#endif
