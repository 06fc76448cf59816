"""Files and tools of other projects: QGroundControl plans (`qgc`), the Crazyflie's
trajectory memory as cflib packs it (`cflib`)."""
