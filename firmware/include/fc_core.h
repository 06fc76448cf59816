/* The flight core behind a transport-free interface: feed sensor samples and commands
 * in, call fc_core_tick at 1 kHz, read setpoints, motor commands and the estimate out.
 * The SITL (firmware/sitl) and a board main wrap the same core; nothing here knows
 * about radios, MAVLink, clocks or threads. No heap: the caller owns the fc_core.
 *
 * Conventions (docs/ARCHITECTURE.md, "Frames, units, quaternions", "Time"): SI units, ENU world (z up, gravity -g z), FLU body,
 * Hamilton quaternions [w, x, y, z] body to world, vehicle time in uint64 us.
 * Functions returning int give FC_OK (0) or a negative FC_ERR_* (fc_status.h). */
#ifndef FC_CORE_H
#define FC_CORE_H

#include <stdint.h>

#include "fc_attpid.h"
#include "fc_commander.h"
#include "fc_ekf.h"
#include "fc_ekf_time.h"
#include "fc_flat.h"
#include "fc_lqr.h"
#include "fc_madgwick.h"
#include "fc_params.h"
#include "fc_shared.h"
#include "fc_power.h"
#include "fc_rotor_ctrl.h"
#include "fc_se3.h"
#include "fc_state.h"
#include "fc_traj.h"

/* Estimate as reported (e.g. as MAVLink ODOMETRY after the NED/FRD conversion). */
typedef struct {
    uint64_t t_us;
    fc_vec3 pos, vel;     /* world ENU */
    fc_quat q;            /* body to world */
    fc_vec3 omega;        /* body rates (bias-corrected gyro) */
    float pos_var[3];     /* covariance diagonal, m^2 */
    float vel_var[3];     /* (m/s)^2 */
    float att_var[3];     /* rad^2, body-frame attitude error */
} fc_estimate;

typedef struct {
    const fc_params *params;
    fc_traj_mem traj;
    fc_commander commander;
    fc_ekf ekf;
    fc_ekf_time est;      /* time-aligned fusion: horizon, IMU ring, output (fc_ekf_time.h) */
    fc_madgwick ahrs;
    fc_se3 se3;
    fc_attpid attpid;
    fc_lqr lqr;           /* Tait-Bryan LQR / LQRi (controller lqr | lqri) */
    fc_flat flat;         /* flatness of the current setpoint */
    fc_motors motors;
    fc_rotor_ctrl rotor;  /* rotor control (4.1): commanded speeds -> duty */
    fc_state state;       /* what the controller used on the last tick */
    fc_state truth;       /* injected true state (FC_ESTIMATOR_PERFECT) */
    int use_truth;
    /* IMU samples since the last tick, averaged into the next tick's prediction. */
    fc_vec3 imu_gyro, imu_acc;     /* the last sample */
    fc_vec3 imu_sum_gyro, imu_sum_acc;
    uint64_t imu_t_us;
    int imu_fresh;                 /* samples in the sums */
    uint64_t now_us;      /* time of the last tick */
    uint32_t ticks;
    uint32_t aid_landings; /* landings commanded because aiding was lost */
    float battery_v;       /* the last battery voltage fed (V; 0: none yet) */
    int battery_low;       /* latched below FC_CORE_LOW_BATTERY_V until reboot */
    uint32_t battery_landings; /* landings commanded because the battery was low */
    fc_traj_refusal refusal; /* why the last define or start of a trajectory was refused */
} fc_core;

/* ---- lifetime ---- */
/* params must outlive the core (the named sets do). The estimate starts at pos0 = 0. */
void fc_core_init(fc_core *c, const fc_params *params);
/* Sets the estimator's position (e.g. the known start pad) with its initial covariance. */
void fc_core_set_initial_position(fc_core *c, fc_vec3 pos);

/* ---- sensors (any combination, any rate; each sample carries its own time) ----
 * IMU samples are averaged and integrated by the next fc_core_tick (up to the last
 * sample's time). Every other measurement is stamped t_us = when it was taken (the
 * sensor's time, on the vehicle clock), queued and fused by the tick at that instant
 * (fc_ekf_time.h: a delayed horizon with IMU re-propagation). Returns FC_OK when
 * queued, FC_ERR_INVALID (not finite, stamp in the future) or FC_ERR_BOUNDS (queue
 * full); the outcome of the fusion is in fc_core_estimator_status. */
/* IMU: gyro rad/s (body), accelerometer m/s^2 specific force (body; +g on z at rest). */
void fc_core_feed_imu(fc_core *c, uint64_t t_us, fc_vec3 gyro, fc_vec3 acc);
/* Motion-capture position (world), standard deviation sigma (m; <= 0: params). */
int fc_core_feed_mocap(fc_core *c, uint64_t t_us, fc_vec3 pos, float sigma);
/* UWB TOA range (m) to an anchor at a known world position (6.39). */
int fc_core_feed_uwb_toa(fc_core *c, uint64_t t_us, fc_vec3 anchor, float range, float sigma);
/* UWB TDOA (6.41): d = |p - anchor_b| - |p - anchor_a| (m). */
int fc_core_feed_uwb_tdoa(fc_core *c, uint64_t t_us, fc_vec3 anchor_a, fc_vec3 anchor_b,
                          float d, float sigma);
/* Laser range (m) along body -z (6.53). Gated to 0 < h < params->laser_max. */
int fc_core_feed_laser(fc_core *c, uint64_t t_us, float range);
/* Optical flow: accumulated pixel counts dx, dy (sensor x, y = body x, y) over dt (s). */
int fc_core_feed_flow(fc_core *c, uint64_t t_us, float dx_px, float dy_px, float dt);
/* Floor target (6.60)-(6.63): the centre of a target at world (tx, ty, 0) seen by the
 * flow camera at pixel offsets (du, dv) from the image centre. */
int fc_core_feed_floor_target(fc_core *c, uint64_t t_us, float tx, float ty, float du, float dv);
/* Estimator configuration: fusion horizon (us, 0: no latency compensation, at most
 * FC_EKF_TIME_MAX_DELAY_US), gyro-bias source of the prediction, attitude source of
 * the controller, innovation gate (standard deviations, <= 0: none). */
int fc_core_set_estimator(fc_core *c, uint32_t delay_us, fc_bias_source bias,
                          fc_attitude_source attitude, float gate_sigma);
/* Estimator health for ESTIMATOR_STATUS: per-sensor counters and which kinds are live
 * (an accepted sample within FC_CORE_AID_TIMEOUT_US of the newest IMU time). */
#define FC_CORE_AID_TIMEOUT_US 500000u
/* Flying without any accepted aiding measurement for this long: the core lands. */
#define FC_CORE_AID_LOST_LAND_US 1000000u
typedef struct {
    fc_meas_stats stats[FC_MEAS_KINDS];
    uint32_t live;        /* bit k: kind k live */
    uint32_t used;        /* bit k: kind k ever accepted */
    int aiding_lost;      /* a used kind went silent and none is live */
    uint32_t failsafe_landings;
    uint32_t covariance_resets;
} fc_estimator_status;
void fc_core_estimator_status(const fc_core *c, fc_estimator_status *out);
/* Measured rotor speeds (rad/s) and currents (A; NULL: none), as a rotor micro-controller
 * would give them (4.2): the closed-loop rotor control (params->rotor_control) and the
 * H_{U->I} estimators (4.8)-(4.13) use the latest sample (fc_rotor_ctrl.h). */
void fc_core_feed_rotor_speeds(fc_core *c, uint64_t t_us, const float omega[4],
                               const float current[4]);
/* Perfect sensors: the true state (world pos/vel, body-to-world q, body rates). Used in
 * place of the estimate when params->estimator is FC_ESTIMATOR_PERFECT or after
 * fc_core_use_true_state(c, 1). */
void fc_core_set_true_state(fc_core *c, const fc_state *truth);
void fc_core_use_true_state(fc_core *c, int on);
/* Low battery (issue 14). The vehicle decides, not the ground nor the simulator: a
 * Crazyflie measures its own battery voltage and must land on its own with no link.
 * Below FC_CORE_LOW_BATTERY_V the core latches "low" (a LiPo's voltage recovers a
 * little at rest: no un-latching until reboot), lands where it is (the commander's
 * landing, as the link-loss and aiding failsafes) and refuses arming and takeoff
 * (FC_ERR_STATE). 3.06 V is 5 % of the charge on the SITL's linear 1S model (3.0 V
 * empty, 4.2 V full: sitl_battery.c), about 20 s of hover: a landing from 2.5 m at
 * land_speed 0.5 m/s takes 5 s, and the manoeuvres of a 360 s mission
 * (vehicle.endurance_s) still end before it. A named define beside the other
 * failsafe limits (FC_CORE_AID_LOST_LAND_US) rather than in the parameter sets:
 * it is a property of the battery, not of the airframe or the gains. */
#define FC_CORE_LOW_BATTERY_V ((float)FC_SHARED_BATTERY_LOW_V) /* facts.toml [battery] low_v */
void fc_core_feed_battery(fc_core *c, uint64_t t_us, float volts);
int fc_core_battery_low(const fc_core *c);

/* ---- commands ---- */
/* Refused (FC_ERR_STATE) while the battery is low, as takeoff is. */
int fc_core_arm(fc_core *c, uint64_t now_us);
int fc_core_disarm(fc_core *c, uint64_t now_us);
/* Climb `height` metres above the current position in `duration` s (<= 0: from
 * params->land_speed). Only when armed. */
int fc_core_takeoff(fc_core *c, uint64_t now_us, float height, float duration);
/* Whether the estimate has live aiding (a fused measurement within the aiding timeout,
 * or the true state): takeoff is refused (FC_ERR_STATE) without it. */
int fc_core_aided(const fc_core *c);
/* Descend to the takeoff height (home z) in `duration` s (<= 0: params->land_speed). */
int fc_core_land(fc_core *c, uint64_t now_us, float duration);
/* Follow the defined trajectory from absolute vehicle time start_us (may be in the
 * future: the vehicle hovers until then) with time scale `scale` (1 = as planned).
 * Refused unless hovering/following and the trajectory is valid. */
int fc_core_start_trajectory(fc_core *c, uint64_t now_us, uint64_t start_us, float scale);
/* Motors off at once, latched until fc_core_disarm. */
void fc_core_emergency_stop(fc_core *c, uint64_t now_us);
/* The ground link is alive (any valid frame from the ground station). */
void fc_core_heartbeat(fc_core *c, uint64_t now_us);

/* ---- trajectory memory ---- */
/* Writes pieces into the fixed memory at [offset, offset + count) (checked). */
int fc_core_write_pieces(fc_core *c, uint32_t offset, const fc_piece *pieces, uint32_t count);
/* Defines the trajectory as pieces [offset, offset + count): validates all of them. */
int fc_core_define_trajectory(fc_core *c, uint32_t offset, uint32_t count);
uint32_t fc_core_trajectory_capacity(void);

/* ---- acceptance: the vehicle refuses what it cannot fly (fc_traj.h) ----
 * Define checks the whole trajectory at scale 1, fc_core_start_trajectory again at its
 * scale; both return FC_ERR_INVALID when refused and fc_core_trajectory_refusal says
 * why (rule, piece, value, limit, time). */
/* The flight volume (axis-aligned box, world ENU, m): the SITL's --volume. FC_OK, or
 * FC_ERR_INVALID (non-finite or min >= max on an axis) and nothing changes. */
int fc_core_set_flight_volume(fc_core *c, fc_vec3 lo, fc_vec3 hi);
int fc_core_set_trajectory_limits(fc_core *c, const fc_traj_limits *limits);
const fc_traj_limits *fc_core_trajectory_limits(const fc_core *c);
/* The whole acceptance check of pieces not (yet) in the memory, as define would run it
 * (at rest on the first piece); for staging an upload. Changes nothing. */
int fc_core_check_pieces(const fc_core *c, const fc_piece *pieces, uint32_t count, float scale,
                         fc_traj_refusal *why);
const fc_traj_refusal *fc_core_trajectory_refusal(const fc_core *c);
/* Ticks whose setpoint came out non-finite and were replaced by the last good one
 * (the vehicle then hovers there). Monotonic: report when it grows. */
uint32_t fc_core_setpoint_faults(const fc_core *c);

/* ---- the 1 kHz step ---- */
/* EKF prediction with the latest IMU sample, commander and setpoint, flatness,
 * controller, saturations, power distribution. */
void fc_core_tick(fc_core *c, uint64_t now_us);

/* ---- outputs ---- */
const fc_motors *fc_core_motors(const fc_core *c); /* omega[4] rad/s, pwm[4] 0..1 */
void fc_core_estimate(const fc_core *c, fc_estimate *out);
const fc_setpoint *fc_core_setpoint(const fc_core *c);
fc_mode fc_core_mode(const fc_core *c);
const char *fc_mode_name(fc_mode m);

#endif
