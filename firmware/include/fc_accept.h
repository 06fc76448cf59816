/* Acceptance of trajectories: what the vehicle can fly, checked on pieces alone (no
 * trajectory memory: fc_traj.h keeps the limits of a vehicle and calls this check). */
#ifndef FC_ACCEPT_H
#define FC_ACCEPT_H

#include <stdint.h>

#include "fc_piece.h"
#include "fc_shared.h"
#include "fc_status.h"

/* What the vehicle can fly:
 * A definition is accepted only when every piece, over its whole duration, at the time
 * scale it is played at (derivative k scales by scale^k) and for HOLD pieces through the
 * smoothing filter (3.36)-(3.40) the player applies, is finite, inside the flight volume
 * and within these derivative bounds. gcs/link/acceptance.py applies the same rules on
 * the ground. The values and why each is what it is: firmware/shared/facts.toml,
 * [acceptance]. */
#define FC_LIMIT_SPEED FC_SHARED_LIMIT_SPEED                       /* m/s */
/* The thrust rule, not an acceleration bound: |a + g e_z| <= the limit, the specific
 * thrust the rotors must give (flatness (3.7)). The |a| <= 10 rule it replaced refused
 * every flip: upside down a = -(g + T/m) e_z with T >= T_min (5.2), |a| >= 10.8. */
#define FC_LIMIT_ACCELERATION FC_SHARED_LIMIT_ACCELERATION         /* m/s^2, |a + g e_z| */
#define FC_LIMIT_JERK FC_SHARED_LIMIT_JERK                         /* m/s^3 */
#define FC_LIMIT_SNAP FC_SHARED_LIMIT_SNAP                         /* m/s^4 */
#define FC_LIMIT_YAW FC_SHARED_LIMIT_YAW                           /* rad */
#define FC_LIMIT_YAW_RATE FC_SHARED_LIMIT_YAW_RATE                 /* rad/s */
#define FC_LIMIT_YAW_ACCELERATION FC_SHARED_LIMIT_YAW_ACCELERATION /* rad/s^2 */
#define FC_LIMIT_VOLUME_MIN_X FC_SHARED_LIMIT_VOLUME_MIN_X
#define FC_LIMIT_VOLUME_MIN_Y FC_SHARED_LIMIT_VOLUME_MIN_Y
#define FC_LIMIT_VOLUME_MIN_Z FC_SHARED_LIMIT_VOLUME_MIN_Z
#define FC_LIMIT_VOLUME_MAX_X FC_SHARED_LIMIT_VOLUME_MAX_X
#define FC_LIMIT_VOLUME_MAX_Y FC_SHARED_LIMIT_VOLUME_MAX_Y
#define FC_LIMIT_VOLUME_MAX_Z FC_SHARED_LIMIT_VOLUME_MAX_Z
/* Time scales fc_player_start accepts: (0, FC_ACCEPT_SCALE_MAX]. */
#define FC_ACCEPT_SCALE_MAX FC_SHARED_ACCEPT_SCALE_MAX
/* Intervals per POLY7 / BEZIER3 / SINUSOID piece of the Taylor bound (facts.toml). */
#define FC_ACCEPT_INTERVALS FC_SHARED_ACCEPT_INTERVALS
/* HOLD pieces: the filter is stepped for at most this many steps per piece, then taken
 * as settled on the held point. Between filter steps the bound is the same Taylor form
 * of the filter state the player extends. */
#define FC_ACCEPT_SETTLE_STEPS FC_SHARED_ACCEPT_SETTLE_STEPS
/* The smoothing filter HOLD pieces go through, (3.40): set from the parameter set by
 * fc_core (fc_traj_set_smoothing); these are the thesis's values. */
#define FC_ACCEPT_SMOOTH_A FC_SHARED_ACCEPT_SMOOTH_A
#define FC_ACCEPT_SMOOTH_H FC_SHARED_ACCEPT_SMOOTH_H
/* g of the thrust rule (the parameter sets' gravity). */
#define FC_ACCEPT_GRAVITY FC_SHARED_ACCEPT_GRAVITY

typedef struct {
    fc_vec3 volume_min, volume_max; /* m, world ENU, axis-aligned box */
    float speed, acceleration, jerk, snap;     /* Euclidean norms of the 3-vectors (acceleration:
                                                  of a + g e_z, the thrust rule) */
    float yaw, yaw_rate, yaw_acceleration;     /* absolute values */
    float smooth_a, smooth_h;                  /* the HOLD filter: pole rad/s, step s */
} fc_traj_limits;

/* Why a definition or a start was refused (rule FC_RULE_NONE when accepted). */
typedef enum {
    FC_RULE_NONE = 0,
    FC_RULE_BOUNDS = 1,       /* count 0 or outside the memory */
    FC_RULE_PIECE = 2,        /* type, duration or a non-finite coefficient */
    FC_RULE_TOTAL_TIME = 3,   /* sum of durations above FC_TRAJ_MAX_TOTAL_US */
    FC_RULE_SCALE = 4,        /* time scale outside (0, FC_ACCEPT_SCALE_MAX] */
    FC_RULE_NONFINITE = 5,    /* evaluates to inf or NaN */
    FC_RULE_VOLUME = 6,       /* position outside the flight volume */
    FC_RULE_SPEED = 7,
    FC_RULE_ACCELERATION = 8,
    FC_RULE_JERK = 9,
    FC_RULE_SNAP = 10,
    FC_RULE_YAW = 11,
    FC_RULE_YAW_RATE = 12,
    FC_RULE_YAW_ACCELERATION = 13
} fc_traj_rule;

typedef struct {
    uint8_t rule;   /* fc_traj_rule */
    uint8_t axis;   /* FC_RULE_VOLUME: 0 x, 1 y, 2 z */
    int16_t piece;  /* index into the checked pieces, -1 when not about one piece */
    float value;    /* the bound where the limit is first exceeded (SI units) */
    float limit;    /* the limit it broke */
    float t;        /* s since the trajectory's start, in played (scaled) time */
    float scale;    /* the time scale checked */
} fc_traj_refusal;

void fc_traj_limits_default(fc_traj_limits *l);
/* All finite and positive, volume min < max on every axis, the filter a > 0 and
 * 1 ms <= h <= 1 s. */
int fc_traj_limits_valid(const fc_traj_limits *l);
/* The whole acceptance check of `count` pieces played at time scale `scale`:
 * per piece (fc_piece_valid), total time, then the bounds above over every piece's
 * whole duration. `initial` is the setpoint the player starts from (the smoothing
 * filter's initial state for a leading HOLD); NULL: at rest on the first piece's
 * start. Reads nothing but its arguments; `why` (may be NULL) gets the first refusal.
 * Returns FC_OK, FC_ERR_BOUNDS (count) or FC_ERR_INVALID.
 * Cost, bounded: count <= 64 pieces; a POLY7/BEZIER3/SINUSOID piece is evaluated on
 * FC_ACCEPT_INTERVALS = 32 intervals x 4 axes x derivatives 0..7; a HOLD piece takes at
 * most FC_ACCEPT_SETTLE_STEPS = 200 filter steps (201 for the last). Measured (host,
 * -O2, callgrind, tools/fc_accept): 64 POLY7 pieces 2.7 M instructions, the worst case
 * 64 HOLD pieces of >= 4 s (12.9 k filter steps) 14 M instructions, ~2 ms on the host;
 * of the order of 100 ms on a 168 MHz Cortex-M4F. Run at upload and START, never per
 * tick (on a board: outside the 1 kHz loop). */
int fc_traj_check_pieces(const fc_traj_limits *lim, const fc_piece *pieces, uint32_t count,
                         float scale, const fc_setpoint *initial, fc_traj_refusal *why);
/* "speed", "volume", ... (the ground's names of the rules). */
const char *fc_traj_rule_name(int rule);

#endif
