"""Bounds on every input, checked before any work starts (issue 15).

Each limit is the reason a number is what it is; an input outside one is an
InputError (exit status 2) naming the file, the field path and the limit.
"""

from __future__ import annotations

import numpy as np

from gcs.facts import PIECE_MAX_DURATION, TRAJ_MAX_TOTAL_US

# ---- files (missions, trajectory CSVs, QGroundControl plans)
MAX_FILE_BYTES = 8 * 1024 * 1024
MAX_JSON_DEPTH = 32  # a mission nests 4 deep, a QGC plan about 7
MAX_INT_DIGITS = 18  # longer integers are read as floats (and then refused where a field needs a bounded number)
MAX_ID_CHARS = 100

# ---- missions
MAX_JOBS = 1000
MAX_OBSTACLES = 100
MAX_COORDINATE_M = 1.0e6  # |x|, |y|, |z| of any point or box corner
MAX_ROOM_EXTENT_M = 200.0  # per axis
MAX_RADIUS_M = 1.0  # Crazyflie-class vehicles (the Crazyflie 2 is 0.05 m)
MIN_MAX_SPEED, MAX_MAX_SPEED = 0.01, 20.0  # m/s
MIN_MAX_ACCELERATION, MAX_MAX_ACCELERATION = 0.01, 100.0  # m/s^2
MAX_ANCHORS = 16  # UWB anchors of a mission (the SITL ranges to 8: gcs.sitl.MAX_SITL_ANCHORS)
MAX_ANCHOR_ROOM_DISTANCE_M = 50.0  # an anchor this far from the room is out of UWB range (DW1000 indoors)

# ---- fleets (issue 14)
MAX_FLEET_VEHICLES = 50  # gcs.flight.MAX_VEHICLES: as many as one ground flies
MAX_SEPARATION_M = 10.0  # semi-axes of the separation ellipsoid (a room is at most 200 m)
DEFAULT_SEPARATION_M = {"horizontal": 0.3, "vertical": 0.6}  # downwash: taller than wide
DEFAULT_ENDURANCE_S = 360.0  # a Crazyflie 2 on its stock 250 mAh battery: about 6-7 min
LANDING_RESERVE_S = 30.0  # kept back from the endurance for the landing (and an aborted approach)
MAX_ENDURANCE_S = 4000.0  # no flight outlasts one trajectory (MAX_TRAJECTORY_S)

# ---- trajectories: the firmware's own bounds (firmware/include/fc_piece.h)
MAX_PIECE_DURATION_S = PIECE_MAX_DURATION  # FC_PIECE_MAX_DURATION (facts.toml [trajectory])
MIN_PIECE_DURATION_S = 1.0e-6  # fc_piece_valid: shorter than the clock resolution
MAX_TRAJECTORY_S = TRAJ_MAX_TOTAL_US / 1e6  # FC_TRAJ_MAX_TOTAL_US (microsecond sums in uint32)
MAX_DWELL_S = MAX_PIECE_DURATION_S  # a dwell is one HOLD piece
MAX_CSV_PIECES = 20000
MAX_COEFFICIENT = float(np.finfo(np.float32).max)  # the firmware stores float32
MAX_SAMPLES = 2_000_000  # flatness preview: duration x rate
MAX_RATE_HZ = 10_000.0

# ---- routing (gcs.planning.routes): points of the visibility graph
MAX_ROUTE_POINTS = 4000
