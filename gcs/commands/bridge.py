"""`gcs bridge`: MAVLink over UDP or serial <-> Zenoh for one vehicle (or, with
--vehicle repeated, the UDP vehicles of a site in one process)."""

from __future__ import annotations


def register(sub) -> None:
    from gcs.link import bridge

    p = sub.add_parser("bridge", help="bridge one vehicle's (or a site's) MAVLink (UDP or serial) to Zenoh",
                       description="Forward one vehicle's MAVLink 2 frames unchanged between UDP on "
                       "127.0.0.1 (a SITL) or a serial radio and the Zenoh key expressions "
                       "fleet/<id>/mav/up|down, with a liveliness token fleet/<id>. --vehicle repeated: one "
                       "process, one Zenoh session and one receive loop for all of them (UDP, free ports).",
                       epilog="example: gcs bridge --vehicle 1 --udp-port 14551 --connect tcp/127.0.0.1:7447; "
                       "gcs bridge --vehicle 1 --vehicle 2 --vehicle 3 --connect tcp/10.0.0.1:7447 --routed")
    bridge.add_arguments(p)
    p.set_defaults(func=bridge.run)
