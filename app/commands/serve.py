"""``lta-console serve``: the operator console — the 500 Hz loop in its own process, the
browser UI (viser) and the JSON status endpoint; prints the URL."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from app.commands.common import RECORDINGS, add_link_flags, add_rerun, link_options, rerun_targets
from robots import registry

NAME = "serve"


def add_parser(sub: argparse._SubParsersAction) -> None:
    s = sub.add_parser("serve", help="start the operator console (MuJoCo in real time + browser UI)")
    s.add_argument("--robot", default=None, help=f"one of {registry.names()} (default {registry.DEFAULT})")
    add_link_flags(s, backend_default=None)
    s.add_argument(
        "--mocap",
        default=None,
        help="virtual (default) | replay:FILE.bvh | axis:HOST:PORT (live Axis BVH broadcast over TCP) | "
        "axis-udp:[HOST:]PORT (its UDP broadcast, received on HOST, default 127.0.0.1)",
    )
    s.add_argument(
        "--mocap-template",
        dest="mocap_template",
        default=None,
        help="BVH file with the streamed avatar's hierarchy (axis:, default: the PN-style sample skeleton)",
    )
    s.add_argument("--calibration", default=None, help="operator calibration TOML (lta-console calibrate)")
    s.add_argument("--host", default=None, help="bind address (default 127.0.0.1)")
    s.add_argument("--port", type=int, default=None, help="console port (default 8080)")
    s.add_argument("--status-port", dest="status_port", type=int, default=None, help="JSON status port")
    s.add_argument("--duration", dest="duration_s", type=float, default=None, help="stop after S seconds")
    s.add_argument("--config", type=Path, default=None, help="TOML file with ServeConfig fields")
    s.add_argument(
        "--no-realtime",
        dest="no_realtime",
        action="store_true",
        help="no SCHED_FIFO, CPU pinning or idle filler; sleep through each tick's slack "
        "(what the tests and CI use; TOML: realtime = false)",
    )
    s.add_argument(
        "--token", default=None, help="browsers must enter it to command (generated for remote hosts)"
    )
    s.add_argument(
        "--dataset",
        default=None,
        help="LeRobot v3.0 dataset DIR for episodes recorded from the console (record panel, "
        "or both hands 'OK' 11000 held 1 s to start / keep, 'three' 10001 to discard)",
    )
    s.add_argument("--task", dest="dataset_task", default=None, help="task text of recorded episodes")
    add_rerun(s)


def load_serve_config(args: argparse.Namespace):
    """ServeConfig from ``--config FILE.toml`` (top-level keys of ServeConfig, a
    ``[teleop]`` table for TeleopConfig), then the CLI flags that were given."""
    import dataclasses
    import tomllib

    from app.commands.teleop_toml import teleop_config
    from app.operator.inputs import MocapFilterConfig
    from app.serve.service import ServeConfig

    cfg = ServeConfig()
    if args.config is not None:
        try:
            data = tomllib.loads(args.config.read_text())
        except (OSError, tomllib.TOMLDecodeError) as exc:
            raise ValueError(f"{args.config}: {exc}") from exc
        teleop = data.pop("teleop", {})
        mocap = data.get("mocap")
        if isinstance(mocap, dict):  # a [mocap] table: source, template and the hand-pose filter
            data.pop("mocap")
            for key, target in (("source", "mocap"), ("template", "mocap_template")):
                if key in mocap:
                    data[target] = mocap.pop(key)
            fknown = {f.name for f in dataclasses.fields(MocapFilterConfig)}
            for k in mocap:
                if k not in fknown:
                    raise ValueError(f"{args.config}: unknown key mocap.{k!r}; known: {sorted(fknown)}")
            data["mocap_filter"] = MocapFilterConfig(**mocap)
        known = {f.name for f in dataclasses.fields(ServeConfig)} - {"teleop", "link"}
        for k in data:
            if k not in known:
                raise ValueError(f"{args.config}: unknown key {k!r}; known: {sorted(known)}")
        cfg = dataclasses.replace(cfg, **data, teleop=teleop_config(teleop, str(args.config)))
    if args.rerun:
        cfg.rerun = tuple(args.rerun)
    names = ("robot", "backend", "mocap", "mocap_template", "calibration", "host", "port", "status_port")
    for name in (*names, "duration_s", "dataset", "dataset_task"):
        v = getattr(args, name)
        if v is not None:
            setattr(cfg, name, v)
    if args.no_realtime:
        cfg.realtime = False
    cfg.link = link_options(args)
    return cfg


def run(args: argparse.Namespace) -> int:
    import faulthandler
    import signal
    import threading

    from app.serve.process import ServiceProcess
    from app.serve.service import ServiceError
    from app.sinks.status_http import StatusServer

    try:
        cfg = load_serve_config(args)
    except ValueError as exc:
        print(f"lta-console serve: {exc}", file=sys.stderr)
        return 2
    rerun_targets(args, "serve")  # checked here; the control process opens the stream
    token = args.token
    if cfg.host not in ("127.0.0.1", "localhost", "::1"):
        if token is None:
            import secrets

            token = secrets.token_urlsafe(9)
        print(
            f"lta-console serve: WARNING: listening on {cfg.host}, reachable from other machines. "
            f"Browsers are view-only until they enter the token: {token}",
            file=sys.stderr,
            flush=True,
        )
    try:
        service = ServiceProcess(cfg)  # the 500 Hz loop, in its own process
    except ServiceError as exc:
        print(f"lta-console serve: {exc}", file=sys.stderr)
        return 2
    from operator_ui.console import Console

    # `kill -USR1 PID` prints every thread's stack to stderr: what a console whose pages
    # stopped updating is doing, without stopping it (the tests do this when a page wait fails)
    faulthandler.register(signal.SIGUSR1, all_threads=True)
    stop = threading.Event()
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda *_: stop.set())
    try:
        console = Console(service, cfg.host, cfg.port, token=token, recordings=RECORDINGS)
        status = StatusServer(
            cfg.host,
            cfg.status_port or cfg.port + 1,
            lambda: (
                service.snapshot().to_json()
                | {
                    "ui_hz": console.ui_hz,
                    "ui": console.health(),
                    "clients": console.clients,
                    "timing": service.snapshot().timing,
                    "scheduling": service.scene.scheduling,
                }
            ),
        )
    except OSError as exc:
        service.stop()
        print(f"lta-console serve: cannot listen on {cfg.host}:{cfg.port}: {exc}", file=sys.stderr)
        return 2
    console.start()
    status.start()
    print(
        f"lta-console: console at http://{cfg.host}:{cfg.port}  (status: http://{cfg.host}:{status.port}/state)"
    )
    print(f"lta-console: robot {cfg.robot}, mocap {cfg.mocap}; Ctrl-C to stop", flush=True)
    while not stop.wait(0.1):
        if not service.running:
            break
    console.stop()
    status.stop()
    service.stop()
    print("lta-console: stopped", flush=True)
    return 0
