"""``lta-console mocap-serve FILE.bvh``: stream a recording the way the Axis software does."""

from __future__ import annotations

import argparse
import sys

from app.commands.checks import COUNT, EXISTING_FILE, PORT_OR_FREE, SPEED
from app.commands.common import listen_problem
from app.commands.specs import HOST, HOST_PORT

NAME = "mocap-serve"


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("mocap-serve", help="stream a BVH file like Axis Neuron (TCP server or UDP sender)")
    p.add_argument("clip", type=EXISTING_FILE, help="BVH file to stream")
    p.add_argument("--tcp", type=PORT_OR_FREE, help="listen on this TCP port (0: any free port, printed)")
    p.add_argument("--udp", type=HOST_PORT, help="send datagrams to HOST:PORT")
    p.add_argument("--format", choices=("string", "binary"), default="string", help="Axis record format")
    p.add_argument("--loop", action="store_true", help="start again after the last frame")
    p.add_argument("--speed", type=SPEED, default=1.0, help="clip seconds per second")
    p.add_argument("--host", type=HOST, default="127.0.0.1", help="TCP bind address (default 127.0.0.1)")
    p.add_argument(
        "--datagram-bytes", dest="datagram_bytes", type=COUNT, help="UDP: split records at N bytes"
    )


def run(args: argparse.Namespace) -> int:
    from app.operator.mocap_server import main as mocap_serve

    if args.tcp is not None and args.udp is None:
        why = listen_problem(args.host, args.tcp)
        if why is not None:
            print(f"lta-console mocap-serve: --tcp {args.tcp}: {why}", file=sys.stderr)
            return 2
    return mocap_serve(args)
