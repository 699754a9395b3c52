"""``edtsim replay RUN.mcap``: publish a recording onto a ROS 2 graph (like ``ros2 bag play --clock``)."""

from __future__ import annotations

import argparse
import sys
import time

from components.contract import NS_PER_S
from edtsim.commands._recording_options import add_allow_partial, add_live
from edtsim.exitcodes import EXIT_INTERRUPTED, EXIT_OK

DESCRIPTION = """Publish the messages of a recording onto the ROS 2 graph in simulation-time order,
each topic with its recorded QoS, and /clock driven from the log (one tick per recorded time,
so nodes with use_sim_time follow it).  --rate R plays at R x real time; --rate max (or 0)
as fast as possible.  --start/--end select a window of simulation time in seconds;
--topics selects topics by name or shell pattern.  Discovery stays on this machine unless
ROS_AUTOMATIC_DISCOVERY_RANGE says otherwise; ROS_DOMAIN_ID is honoured.  Needs rclpy and
the message packages (pip install -e '.[ros]')."""

EPILOG = """examples:
  edtsim replay runs/short/run.mcap
  edtsim replay run.mcap --rate 100 --topics '/edt/tether/*' --delay 2
  edtsim replay run.mcap --rate max --start 600 --end 1200 --loop
  edtsim replay run.mcap --list"""


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "replay",
        help="publish a recording onto a ROS 2 graph",
        description=DESCRIPTION,
        epilog=EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("mcap", metavar="RUN.mcap", help="recording (edtsim run, or any ROS 2 MCAP of CDR messages)")
    p.add_argument("--rate", default="1", metavar="R", help="real-time factor (> 0), or 'max' / 0: as fast as possible")
    p.add_argument("--topics", nargs="+", metavar="TOPIC", help="topics (names or patterns such as '/edt/tether/*')")
    p.add_argument("--start", type=float, metavar="S", help="first simulation time to publish, s")
    p.add_argument("--end", type=float, metavar="E", help="last simulation time to publish, s")
    p.add_argument("--loop", action="store_true", help="start again at the end (until Ctrl-C)")
    p.add_argument("--delay", type=float, default=0.0, metavar="SECONDS", help="wait before publishing (discovery)")
    p.add_argument(
        "--wait-for-subscribers",
        type=int,
        default=0,
        metavar="N",
        help="before the delay, wait (up to 30 s) until N subscriptions in all are matched (/clock included)",
    )
    p.add_argument("--no-clock", action="store_true", help="do not publish /clock")
    add_allow_partial(p, "publish")
    p.add_argument("--list", action="store_true", help="list the topics (type, QoS, count) and exit")
    add_live(p, "the recording (instead of ROS 2)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=main)


def _list(rec) -> None:
    width = max((len(t) for t in rec.topics), default=0)
    for t, info in rec.topics.items():
        qos = info.qos_profiles[0] if info.qos_profiles else {}
        q = f"{qos.get('reliability', '?')}/{qos.get('history', '?')}:{qos.get('depth', '?')}" if qos else "no QoS"
        count = "?" if info.message_count is None else info.message_count
        print(f"{t:<{width}}  {info.msg_type:<34} {q:<24} {count}")


def _serve_live(rec, args, rate) -> int:
    from edtsim.live import LiveServer, serve_recording  # lazy: CLI start-up (edtsim --help)

    server = LiveServer(args.live, rate)
    if not args.quiet:
        print(f"live: {server.url} (Foxglove: Open connection → Foxglove WebSocket)", file=sys.stderr)
    try:
        if args.delay:
            time.sleep(args.delay)
        while True:
            sent = serve_recording(rec, server, args.topics, args.start, args.end)
            if not args.loop:
                break
            server.restart_pacing()
    except KeyboardInterrupt:
        return EXIT_INTERRUPTED
    finally:
        server.stop()
    if not args.quiet:
        print(f"served {sent} messages", file=sys.stderr)
    return EXIT_OK


def main(args) -> int:
    from edtsim.replay import Recording, RecordingError, parse_rate, play  # lazy: CLI start-up (edtsim --help)

    rec = Recording(args.mcap, allow_partial=args.allow_partial)
    if rec.partial:
        print(f"warning: {rec.damage_note()}", file=sys.stderr)
    if args.list:
        _list(rec)
        return EXIT_OK
    rate = parse_rate(args.rate)
    if args.live is not None:
        return _serve_live(rec, args, rate)
    if args.wait_for_subscribers < 0:
        raise RecordingError(f"--wait-for-subscribers {args.wait_for_subscribers}: must be ≥ 0")
    bar = None
    progress = None
    if not args.quiet:
        from tqdm import tqdm

        def progress(done: int, planned: int) -> None:
            nonlocal bar
            if bar is None:
                bar = tqdm(
                    total=None if args.loop else planned or None, unit="msg", file=sys.stderr, dynamic_ncols=True
                )
            bar.update(done - bar.n)

    try:
        stats = play(
            rec,
            rate=rate,
            topics=args.topics,
            start_s=args.start,
            end_s=args.end,
            loop=args.loop,
            delay_s=args.delay,
            wait_for_subscribers=args.wait_for_subscribers,
            clock=not args.no_clock,
            progress=progress,
        )
    finally:
        if bar is not None:
            bar.close()
    if stats.skipped:
        print(f"warning: not published (message package not installed): {', '.join(stats.skipped)}", file=sys.stderr)
    if not args.quiet:
        span = ""
        if stats.first_ns is not None:
            first = (stats.first_ns - rec.log_offset_ns) / NS_PER_S
            last = (stats.last_ns - rec.log_offset_ns) / NS_PER_S
            span = f", t = {first:g} … {last:g} s"
        print(
            f"published {stats.messages} messages on {len(stats.topics)} topics and {stats.clock_ticks} /clock ticks"
            f"{span} in {stats.wall_s:.2f} s",
            file=sys.stderr,
        )
    return EXIT_INTERRUPTED if stats.interrupted else EXIT_OK
