"""Bits of the per-sample flags inside the flatness kernel, and the rows of the
(5, N) boolean `state` it returns (shared by the kernel and `gcs.flatness`, and light
to import)."""

FREE_FALL, AXIS_SINGULAR, DET_SINGULAR, A33_SINGULAR, RATE_BAD, ROTOR_BAD, THRUST_BAD = (1 << i for i in range(7))
SINGULAR = FREE_FALL | AXIS_SINGULAR | DET_SINGULAR | A33_SINGULAR

# rows of `state`: FEASIBLE is "no flag set"; the others are the reasons of
# `gcs.flatness.FlatStates.reasons`, named in REASON_ROWS
FEASIBLE, SINGULAR_ROW, ROTOR_ROW, THRUST_ROW, RATE_ROW = range(5)
REASON_ROWS = {"singular": SINGULAR_ROW, "rotor_speed": ROTOR_ROW, "thrust": THRUST_ROW, "body_rate": RATE_ROW}
