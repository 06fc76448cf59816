/* Trajectory memory and evaluation of pieces (docs/ARCHITECTURE.md, "Trajectory pieces"):
 *   POLY7    c[axis][0..7]: ascending coefficients in time local to the piece,
 *            axis 0..3 = x, y, z, yaw (the Crazyflie poly4d layout);
 *   BEZIER3  c[axis][0..3]: control points b0..b3 of the cubic Bezier (3.42)-(3.43),
 *            parameter s = t / duration;
 *   SINUSOID c[axis][0..5]: A, B, C, t0, omega, phi of (A + B t) sin(omega (t0 + t)
 *            + phi) + C, (3.44);
 *   HOLD     c[axis][0]: the point held for `duration`; smoothed on board by the
 *            filter of (3.39)-(3.40) (fc_smooth.h).
 * A definition selects `count` pieces from `offset`; the memory checks bounds and
 * finiteness and never reads outside its buffer. */
#ifndef FC_TRAJ_H
#define FC_TRAJ_H

#include <stdint.h>

#include "fc_accept.h"
#include "fc_piece.h"
#include "fc_state.h"
#include "fc_status.h"

typedef enum {
    FC_TRAJ_UNDEFINED = 0, /* nothing defined (or pieces rewritten since) */
    FC_TRAJ_VALID = 1,
    FC_TRAJ_INVALID = 2 /* the last define call was refused */
} fc_traj_status;

typedef struct {
    fc_piece pieces[FC_TRAJ_CAPACITY];
    /* Of the current definition: */
    uint16_t offset, count;
    uint8_t status;                          /* fc_traj_status */
    uint8_t has_hold;                        /* any HOLD piece in the definition */
    uint32_t end_us[FC_TRAJ_CAPACITY];       /* cumulative end time of piece i of the definition */
    uint32_t total_us;
    fc_traj_limits limits;                   /* acceptance limits (defaults at init) */
    fc_traj_refusal refusal;                 /* why the last define was refused */
} fc_traj_mem;


void fc_traj_init(fc_traj_mem *m);
/* Copies `count` pieces into the buffer at `offset`. Each piece is checked (type,
 * duration in (0, FC_PIECE_MAX_DURATION], finite coefficients); nothing is written
 * when any check fails. A write overlapping the current definition undefines it. */
int fc_traj_write(fc_traj_mem *m, uint32_t offset, const fc_piece *pieces, uint32_t count);
/* Selects pieces [offset, offset + count) as the trajectory after the whole acceptance
 * check at scale 1 (fc_traj_check_pieces, the filter starting at rest on the first
 * piece's start). On failure the status becomes FC_TRAJ_INVALID and m->refusal says why. */
int fc_traj_define(fc_traj_mem *m, uint32_t offset, uint32_t count);
/* The vehicle's acceptance limits (fc_accept.h; fc_traj_limits_default at init):
 * replaces them (fc_traj_limits_valid), else FC_ERR_INVALID and nothing changes. Takes
 * effect at the next define or start (START always re-checks). */
int fc_traj_set_limits(fc_traj_mem *m, const fc_traj_limits *l);
/* The flight volume alone (the SITL's --volume). */
int fc_traj_set_volume(fc_traj_mem *m, fc_vec3 lo, fc_vec3 hi);
/* The filter HOLD pieces are smoothed by (the player's, from the parameter set). */
int fc_traj_set_smoothing(fc_traj_mem *m, float a, float h);
/* fc_traj_check_pieces over the current definition with the memory's limits
 * (FC_ERR_INVALID when none is valid). */
int fc_traj_check_definition(const fc_traj_mem *m, float scale, const fc_setpoint *initial,
                             fc_traj_refusal *why);

/* Locates trajectory time tau_us (microseconds since start, already scaled) in the
 * definition: index into the definition and local time in seconds. `hint` speeds up
 * sequential playback (pass the last index, or 0). Times past the end give the last
 * piece at its end. Returns the index, or -1 when nothing valid is defined. */
int fc_traj_locate(const fc_traj_mem *m, uint64_t tau_us, int hint, float *t_local);
const fc_piece *fc_traj_piece(const fc_traj_mem *m, int index);

#endif
