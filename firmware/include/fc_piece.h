/* Trajectory pieces and their evaluation (docs/ARCHITECTURE.md, "Trajectory pieces"):
 *   POLY7    c[axis][0..7]: ascending coefficients in time local to the piece,
 *            axis 0..3 = x, y, z, yaw (the Crazyflie poly4d layout);
 *   BEZIER3  c[axis][0..3]: control points b0..b3 of the cubic Bezier (3.42)-(3.43),
 *            parameter s = t / duration;
 *   SINUSOID c[axis][0..5]: A, B, C, t0, omega, phi of (A + B t) sin(omega (t0 + t)
 *            + phi) + C, (3.44);
 *   HOLD     c[axis][0]: the point held for `duration`; smoothed on board by the
 *            filter of (3.39)-(3.40) (fc_smooth.h).
 * The memory that holds them is fc_traj.h; what the vehicle accepts, fc_accept.h. */
#ifndef FC_PIECE_H
#define FC_PIECE_H

#include <stdint.h>

#include "fc_shared.h"
#include "fc_state.h"

/* Sizes, piece types and limits shared with the ground: firmware/shared/facts.toml
 * (generated fc_shared.h; gcs/facts.py reads the same file). */
#define FC_TRAJ_CAPACITY FC_SHARED_TRAJ_CAPACITY
#define FC_PIECE_COEFFS FC_SHARED_PIECE_COEFFS
/* Longest accepted piece and trajectory (keeps microsecond sums in uint32). */
#define FC_PIECE_MAX_DURATION FC_SHARED_PIECE_MAX_DURATION
#define FC_TRAJ_MAX_TOTAL_US FC_SHARED_TRAJ_MAX_TOTAL_US

typedef enum {
    FC_PIECE_POLY7 = FC_SHARED_PIECE_POLY7,
    FC_PIECE_BEZIER3 = FC_SHARED_PIECE_BEZIER3,
    FC_PIECE_SINUSOID = FC_SHARED_PIECE_SINUSOID,
    FC_PIECE_HOLD = FC_SHARED_PIECE_HOLD
} fc_piece_type;

typedef struct {
    uint8_t type;   /* fc_piece_type */
    float duration; /* s, > 0 and finite */
    float c[4][FC_PIECE_COEFFS];
} fc_piece;

/* Whether one piece can be played: type, duration in (0, FC_PIECE_MAX_DURATION],
 * finite coefficients and finite values at its ends and middle. */
int fc_piece_valid(const fc_piece *p);
/* Every field of the setpoint finite. */
int fc_setpoint_finite(const fc_setpoint *s);
/* Evaluates one piece at local time t (clamped to [0, duration]). HOLD gives the
 * point with zero derivatives. */
void fc_piece_eval(const fc_piece *p, float t, fc_setpoint *out);

#endif
