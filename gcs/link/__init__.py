"""The link: MAVLink 2 frames of the gcs dialect on Zenoh key expressions.

- `dialect`: the generated pymavlink module of firmware/mavlink/gcs.xml.
- `frames`: NED/FRD (wire) -> ENU/FLU (inside), the one place on the ground side.
- `transport`: Zenoh sessions (peer mode on loopback by default) and key expressions.
- `bridge`: MAVLink over UDP (SITL) or serial <-> Zenoh, frames forwarded unchanged
  (one vehicle, or a site: several UDP vehicles on one session and one loop).
- `upload`: the ground side of the reliable, atomic trajectory upload.
- `signing`: fleet keys and MAVLink 2 signing.
- `tlog`: flight logs (each frame after a big-endian uint64 microsecond timestamp).
"""
