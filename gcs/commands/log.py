"""`gcs log export FILE.tlog -o FILE.mcap`: flight logs for Foxglove (gcs.logs)."""

from __future__ import annotations

from gcs.cli import print_json


def register(sub) -> None:
    p = sub.add_parser(
        "log",
        help="flight logs (.tlog): export to MCAP for Foxglove, summarise",
        description="Work with flight logs in the MAVLink .tlog convention (every frame of "
        "both directions, each after a big-endian uint64 microsecond timestamp).",
        epilog="example: gcs log export logs/flight-20261213T113444Z.tlog -o flight.mcap",
    )
    ops = p.add_subparsers(dest="op", metavar="OP")
    ops.required = True
    e = ops.add_parser(
        "export",
        help="tlog -> MCAP with Foxglove schemas",
        description="Write an MCAP file that Foxglove opens: estimate, truth and setpoint "
        "poses (foxglove.PoseInFrame, ENU 'world' frame), frame transforms "
        "(foxglove.FrameTransform on /tf), ENU state and tracking-error series, and every "
        "MAVLink message of both directions as its fields (JSON encoding).",
        epilog="example: gcs log export flight.tlog -o flight.mcap --json",
    )
    e.add_argument("tlog", help="flight log (.tlog)")
    e.add_argument("-o", "--output", required=True, help="MCAP file to write")
    e.add_argument("--json", action="store_true", help="print one JSON document")
    e.set_defaults(func=run_export)

    s = ops.add_parser(
        "info",
        help="count the frames of a tlog by message type",
        description="Decode every frame of a tlog with the project's MAVLink dialect and "
        "count them by message, with the time span and any bad or cut-off frames.",
        epilog="example: gcs log info flight.tlog --json",
    )
    s.add_argument("tlog", help="flight log (.tlog)")
    s.add_argument("--json", action="store_true", help="print one JSON document")
    s.set_defaults(func=run_info)


def run_export(args) -> int:
    from gcs.logs.mcap_export import export

    doc = export(args.tlog, args.output)
    if args.json:
        print_json(doc)
    else:
        print(f"{args.tlog} -> {args.output}: {doc['records']} frames ({doc['decoded']} decoded), "
              f"{doc['duration_s']:.1f} s, {len(doc['topics'])} topics")
        if doc["truncated_at"] is not None:
            print(f"note: the last record (byte {doc['truncated_at']}) is cut short and was left out")
    return 0


def run_info(args) -> int:
    from gcs.logs import tlog

    st = tlog.Stats()
    for _ in tlog.decode(args.tlog, stats=st):
        pass
    doc = {"tlog": args.tlog, "records": st.records, "decoded": st.decoded, "bad_crc": st.bad_crc,
           "unknown": st.unknown, "truncated_at": st.truncated_at,
           "duration_s": (st.last_us - st.first_us) * 1e-6 if st.records else 0.0,
           "messages": dict(sorted(st.by_type.items()))}
    if args.json:
        print_json(doc)
    else:
        print(f"{args.tlog}: {st.records} frames over {doc['duration_s']:.3f} s, {st.decoded} decoded, "
              f"{st.bad_crc} bad CRC, {st.unknown} unknown")
        for k, v in doc["messages"].items():
            print(f"  {k:32s} {v}")
    return 0
