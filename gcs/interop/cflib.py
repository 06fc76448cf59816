"""The Crazyflie's trajectory memory, as Bitcraze's cflib fills it.

cflib (cflib.crazyflie.mem.trajectory_memory, class Poly4D, method pack) writes each
uncompressed piece as 8 float32 coefficients of x, then of y, z and yaw (ascending
powers of the time local to the piece), then the duration as float32, all
little-endian: 33 x 4 = 132 bytes a piece. The firmware's trajectory memory holds
4096 bytes (crazyflie-firmware, src/modules/interface/crtp_commander_high_level.h,
TRAJECTORY_MEMORY_SIZE), so at most 31 pieces fit. Yaw is in radians, as in our CSV
and in the firmware's poly4d.

The bytes are what `TrajectoryMemory.write_data` sends to address 0; upload them with
cflib and define the trajectory with `high_level_commander.define_trajectory(id, 0,
pieces)`.
"""

from __future__ import annotations

import struct

import numpy as np

from gcs.errors import InputError
from gcs.trajectory import Trajectory

DEGREE = 7  # poly4d: 8 coefficients per axis
PIECE_BYTES = 4 * (4 * (DEGREE + 1) + 1)  # 132
MEMORY_BYTES = 4096
MAX_PIECES = MEMORY_BYTES // PIECE_BYTES  # 31
_F32_MAX = float(np.finfo(np.float32).max)


def pack(traj: Trajectory, source: str = "<trajectory>") -> bytes:
    """The trajectory-memory image of a trajectory (degree <= 7, <= 31 pieces)."""
    if traj.degree > DEGREE:
        raise InputError(f"{source}: degree {traj.degree} pieces do not fit the Crazyflie's poly4d (degree <= {DEGREE})")
    if traj.pieces > MAX_PIECES:
        raise InputError(
            f"{source}: {traj.pieces} pieces do not fit the Crazyflie's {MEMORY_BYTES}-byte trajectory memory "
            f"(at most {MAX_PIECES} pieces of {PIECE_BYTES} bytes)"
        )
    c = np.zeros((traj.pieces, 4, DEGREE + 1))
    c[:, :, : traj.degree + 1] = traj.coeffs
    big = np.argwhere(np.abs(c) > _F32_MAX)
    if big.size:
        k, a, i = big[0]
        raise InputError(f"{source}: piece {k + 1}: {'x y z yaw'.split()[a]}^{i} = {c[k, a, i]:g} does not fit a float32")
    out = bytearray()
    for k in range(traj.pieces):
        out += struct.pack("<32f", *c[k].reshape(-1))  # x^0..x^7, y^0.., z^0.., yaw^0..
        out += struct.pack("<f", traj.durations[k])
    return bytes(out)


def unpack(data: bytes) -> Trajectory:
    """The pieces of a trajectory-memory image (float32 values, widened)."""
    if len(data) % PIECE_BYTES or not data:
        raise ValueError(f"a trajectory-memory image is a multiple of {PIECE_BYTES} bytes, got {len(data)}")
    rows = np.frombuffer(data, dtype="<f4").reshape(-1, 33).astype(float)
    return Trajectory(rows[:, 32], rows[:, :32].reshape(-1, 4, DEGREE + 1))
