/* Vehicle physics of the SITL (double precision: this is the "truth").
 *
 * Rigid body: the quaternion Newton-Euler model (2.39) / (A.57)-(A.60),
 *   p_dot = v
 *   v_dot = R T e3 / m - g e3 - R D_B R^T v / m           (drag in the body frame, 2.13)
 *   q_dot = 1/2 q (x) [0, w]                              (2.33), Hamilton, body to world
 *   w_dot = I^-1 (tau - w x I w)                          (2.38)
 * with (T, tau) from the rotor speeds by the maps (2.9) ("x") or (2.10) ("+"), rotor
 * numbering 1 front right, 2 back right, 3 back left, 4 front left, and yaw torque
 * b Omega^2 with signs (-, +, -, +) (A.4).
 *
 * Rotors: a first-order lag of each rotor speed towards the commanded speed,
 *   Omega_dot_i = (Omega_cmd,i - Omega_i) / tau_rotor,
 * instead of the DC model of 2.3. Reason: the DC model (2.41)-(2.47) with Table A.2
 * is driven by a voltage, and its steady state (2.45), Omega = Kt U / (b R + Kt Ke), is
 * linear in the duty cycle, while the identified thrust map T(d) = 0.35 d + 0.26 d^2
 * (Table A.1) the core inverts implies Omega ~ sqrt(T(d)): at hover the two disagree by
 * about 25 % (1335 vs 1735 rad/s), so the vehicle would not hover on the core's own
 * map. The lag keeps the rotor's bandwidth as a parameter (tau_rotor) and commands
 * rotor speed, which is what the core outputs.
 *
 * Integration: classic RK4 on the 17-vector [p, v, q, w, Omega] with the command held
 * over the step, quaternion renormalised after every step.
 *
 * Ground contact: the floor is z = 0. While the vehicle touches it and the vertical
 * thrust does not exceed its weight, it rests: velocity and body rates zero, roll and
 * pitch levelled (yaw kept), z = 0. This is the landed state. A step that would end
 * below the floor ends on it with the downward velocity removed (an inelastic touch). */
#ifndef SITL_PHYSICS_H
#define SITL_PHYSICS_H

#include "fc_params.h"

#define SITL_NX 17
enum { SITL_P = 0, SITL_V = 3, SITL_Q = 6, SITL_W = 10, SITL_R = 13 };

typedef struct {
    double mass, gravity, inertia[3], arm, k, b, drag[3];
    double omega_max, tau_rotor;
    int plus; /* rotor configuration: 0 "x" (2.9), 1 "+" (2.10) */
} sitl_body_params;

typedef struct {
    double x[SITL_NX];
    int on_ground; /* touching the floor */
    int landed;    /* resting on the floor (on_ground and thrust <= weight) */
    double acc[3]; /* world acceleration over the last step (for the IMU) */
} sitl_body;

/* Physical parameters from the core's named set (the same vehicle), with the body drag
 * D_B = diag(drag) kg/s (the gcs.model placeholder values, 2.13) and tau_rotor (s). */
void sitl_body_params_from(sitl_body_params *bp, const fc_params *p);

/* (T, tau_x, tau_y, tau_z) from four rotor speeds. */
void sitl_rotor_wrench(const sitl_body_params *bp, const double omega[4], double u[4]);

/* Rigid-body derivative (2.39) of the 13-state [p, v, q, w] for the wrench u =
 * [T, tau] (shared-vector cross-check with gcs.model.rigid_body.quaternion_dynamics). */
void sitl_rigid_deriv(const sitl_body_params *bp, const double x[13], const double u[4],
                      double dx[13]);

/* Derivative of the full 17-state with rotor lag, commanded rotor speeds held. */
void sitl_body_deriv(const sitl_body_params *bp, const double x[SITL_NX],
                     const double omega_cmd[4], double dx[SITL_NX]);

/* Body at rest on the floor at (x, y, 0), level, yaw 0. */
void sitl_body_init(sitl_body *b, const double pos[3]);

/* One RK4 step of dt seconds with ground contact. */
void sitl_body_step(const sitl_body_params *bp, sitl_body *b, const double omega_cmd[4],
                    double dt);

/* Accelerometer specific force in the body frame, R^T (a + g e3) (m/s^2). */
void sitl_body_specific_force(const sitl_body_params *bp, const sitl_body *b, double f[3]);

/* Rotation matrix body to world of the unit quaternion q = [w, x, y, z]. */
void sitl_quat_to_mat(const double q[4], double R[3][3]);

#endif
