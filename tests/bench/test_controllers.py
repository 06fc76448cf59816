"""gcs bench controllers (Tables 5.2-5.3 with the core's C controllers): the integral
states remove the mass-load elevation error the LQR keeps, the LQR family beats the
Table 5.1 PID with ideal rotors, and every row carries the printed values."""

from __future__ import annotations

import argparse
import os

from gcs.bench import controllers


def test_tables_with_ideal_rotors():
    args = argparse.Namespace(duration=40.0, params="thesis", no_build=False,
                              build_dir=os.environ.get("GCS_FC_BUILD", str(controllers.ROOT / "build" / "firmware")))
    r = controllers.run(args)
    tv = r["ideal_rotors"]["thesis_columns (TV)"]
    for what in ("elevation", "attitude"):
        for row in tv[what]:
            assert {"thesis_E_PID", "thesis_E_LQR", "thesis_E_LQRiAW"} <= set(row)
            assert row["E_LQRiAW"] == 1.0 and row["E_PID"] > row["E_LQR"]
    mass = next(row for row in tv["elevation"] if row["test"] == "mass load")
    assert mass["E1_abs"]["LQR"] > 1.3 * mass["E1_abs"]["LQRiAW"]
    assert "lost_at_s" in r["dc_rotors"]["costs 5.2"]["elevation"][0]
