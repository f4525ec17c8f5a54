"""``lta-console mocap-serve FILE.bvh``: stream a recording like the Axis software, for tests and demos.

``--tcp PORT`` listens on ``--host`` (127.0.0.1 by default) like Axis Neuron's TCP BVH
broadcast; ``--udp HOST:PORT`` sends datagrams there like its UDP broadcast. The
records are :mod:`mocap_adapters.axis_broadcaster`'s.
"""

from __future__ import annotations

import signal
import sys
import threading
from pathlib import Path

from mocap_adapters.axis_broadcaster import AxisBroadcaster, BroadcastError
from mocap_adapters.bvh import BvhError, load_bvh


def parse_udp(spec: str) -> tuple[str, int]:
    host, sep, port = spec.rpartition(":")
    if not sep or not host or not port.isdigit() or not 0 < int(port) < 65536:
        raise BroadcastError(f"--udp HOST:PORT: cannot read host and port from {spec!r}")
    return host, int(port)


def run(
    clip_path: Path,
    tcp: int | None,
    udp: str | None,
    fmt: str,
    loop: bool,
    speed: float,
    host: str,
    datagram_bytes: int | None,
) -> int:
    if (tcp is None) == (udp is None):
        raise BroadcastError("give exactly one of --tcp PORT or --udp HOST:PORT")
    try:
        clip = load_bvh(clip_path)
    except (BvhError, OSError) as exc:
        raise BroadcastError(str(exc)) from exc
    b = AxisBroadcaster(clip, fmt=fmt, loop=loop, speed=speed, datagram_bytes=datagram_bytes)
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda *_: b.stop())
    rate = 1.0 / b.period_s
    if udp is not None:
        h, p = parse_udp(udp)
        print(f"mocap-serve: {clip_path} -> udp {h}:{p}, {fmt}, {rate:.1f} frames/s", flush=True)
        b.send_udp(h, p)
    else:
        ready = threading.Event()
        t = threading.Thread(target=b.serve_tcp, args=(host, tcp, ready), daemon=True)
        t.start()
        if not ready.wait(5.0):
            raise BroadcastError(f"--tcp {tcp}: could not listen on {host}:{tcp}")
        print(f"mocap-serve: {clip_path} on tcp {host}:{b.port}, {fmt}, {rate:.1f} frames/s", flush=True)
        while t.is_alive():
            t.join(0.2)
            if b.done.is_set() and not loop:
                print(
                    "mocap-serve: end of the clip; connection held open, silent (Ctrl-C to stop)", flush=True
                )
                b.done.clear()
    print(f"mocap-serve: sent {b.sent} frames", flush=True)
    return 0


def main(args) -> int:
    try:
        return run(
            args.clip, args.tcp, args.udp, args.format, args.loop, args.speed, args.host, args.datagram_bytes
        )
    except (BroadcastError, OSError) as exc:
        print(f"lta-console mocap-serve: {exc}", file=sys.stderr)
        return 2
