"""Flags and helpers several subcommands share: ``--rerun``, the robot link, reports, and
the check that a port can be listened on before a command starts its servers."""

from __future__ import annotations

import argparse
import json
import signal
import socket
import sys
from contextlib import ExitStack
from pathlib import Path

from app.commands.checks import EXISTING_FILE, MILLISECONDS
from app.commands.specs import BACKEND, RERUN, ROBOT_ID, ZENOH_CONNECT, ZENOH_LISTEN

RECORDINGS = Path(__file__).resolve().parents[2] / "recordings"
SAMPLE_CLIP = RECORDINGS / "sample_all_strategies.bvh"


def add_rerun(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--rerun",
        action="append",
        type=RERUN,
        metavar="spawn|serve[=PORT]|connect=URL|save=PATH.rrd",
        help="stream telemetry to Rerun (repeatable; app/sinks/rerun_target.py)",
    )


def rerun_targets(args: argparse.Namespace, command: str) -> tuple:
    """The parsed ``--rerun`` values (checked at parse time already); SIGTERM then exits
    through ``finally`` blocks (so a recording is closed with its footer), as SIGINT does."""
    from app.sinks.rerun_target import RerunTargetError, parse_targets

    try:
        targets = parse_targets(args.rerun)
    except RerunTargetError as exc:
        print(f"lta-console {command}: {exc}", file=sys.stderr)
        raise SystemExit(2) from exc
    if targets:
        signal.signal(signal.SIGTERM, lambda *_: sys.exit(143))
    return targets


def add_link_flags(p: argparse.ArgumentParser, backend_default: str | None = "mujoco") -> None:
    """--backend, --connect / --listen, --zenoh-config, --robot-id, --view-only, --stale-ms."""
    p.add_argument(
        "--backend",
        type=BACKEND,
        default=backend_default,
        help="mujoco (in-process simulation) | zenoh (robot over Zenoh)",
    )
    p.add_argument(
        "--connect",
        action="append",
        type=ZENOH_CONNECT,
        default=[],
        help="Zenoh endpoint, e.g. tcp/127.0.0.1:7447",
    )
    p.add_argument(
        "--listen", action="append", type=ZENOH_LISTEN, default=[], help="Zenoh endpoint to listen on"
    )
    p.add_argument(
        "--zenoh-config", dest="zenoh_config", type=EXISTING_FILE, help="Zenoh JSON5 configuration file"
    )
    p.add_argument(
        "--robot-id", dest="robot_id", type=ROBOT_ID, help="key prefix lta/<robot_id>/ (default: --robot)"
    )
    p.add_argument("--view-only", dest="view_only", action="store_true", help="watch, never claim control")
    p.add_argument(
        "--stale-ms",
        dest="stale_ms",
        type=MILLISECONDS,
        default=100.0,
        help="robot state older than this: hold (TS0)",
    )


def link_options(args: argparse.Namespace):
    """The :class:`~app.backends.options.BackendOptions` of the link flags."""
    from app.backends.options import BackendOptions

    return BackendOptions(
        connect=tuple(args.connect),
        listen=tuple(args.listen),
        zenoh_config=args.zenoh_config,
        view_only=args.view_only,
        robot_id=args.robot_id,
        stale_s=args.stale_ms * 1e-3,
    )


def write_report(path: Path, report: dict) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(report, indent=2, default=float))


def resolve_problem(host: str) -> str | None:
    """Why ``host`` names no local address to listen on (None: it does)."""
    try:
        socket.getaddrinfo(host, None, type=socket.SOCK_STREAM, flags=socket.AI_PASSIVE)
    except (OSError, UnicodeError, TypeError) as exc:
        return f"cannot resolve it ({exc.args[-1] if exc.args else exc})"
    return None


def listen_problem(host: str, port: int) -> str | None:
    """Why a server cannot listen on ``host:port`` now (None: it can). Binds every address
    ``host`` resolves to, as asyncio's and http.server's servers do, then lets go."""
    if not 0 <= port <= 65535:
        return f"{port} is not a port (1 to 65535)"
    try:
        infos = socket.getaddrinfo(host, port, type=socket.SOCK_STREAM, flags=socket.AI_PASSIVE)
    except (OSError, UnicodeError) as exc:
        return f"cannot resolve {host!r}: {exc.args[-1] if exc.args else exc}"
    with ExitStack() as stack:
        for family, kind, proto, _, addr in infos:
            s = stack.enter_context(socket.socket(family, kind, proto))
            s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
            try:
                s.bind(addr)
            except OSError as exc:
                return f"cannot listen on {host}:{port}: {exc.strerror or exc}"
    return None
