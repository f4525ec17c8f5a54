"""``lta-console``: command-line entry point.

Subcommands:
    replay FILE.bvh   drive the simulated robot from a recorded clip, headless, print/write a report
    robots            list the robots in the registry
    walk              walk the simulated robot headless (gait scheduler, estimator, metrics)
    serve             start the operator console: MuJoCo in real time, browser UI, prints the URL
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from robots import registry

RECORDINGS = Path(__file__).resolve().parents[1] / "recordings"
SAMPLE_CLIP = RECORDINGS / "sample_all_strategies.bvh"


def _replay_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("replay", help="replay a BVH clip headless through the controller and MuJoCo")
    p.add_argument("clip", type=Path, help="BVH file (Perception Neuron / Axis Studio or any BVH with hips)")
    p.add_argument("--robot", default=registry.DEFAULT, help=f"one of {registry.names()}")
    p.add_argument(
        "--headless", action="store_true", help="no viewer (the replay is always headless for now)"
    )
    p.add_argument("--speed", type=float, default=1.0, help="mocap seconds per simulated second")
    p.add_argument("--report", type=Path, help="write the report JSON here")
    p.add_argument("--trace", type=Path, help="write one CSV row per controller tick here")
    p.add_argument("--mirror", action="store_true", help="the LEFT hand is the control hand")
    p.add_argument(
        "--duration", type=float, help="stop after this many simulated seconds (default: clip + 1 s)"
    )
    p.add_argument(
        "--controller",
        choices=("wbc", "direct"),
        default="wbc",
        help="wbc: thesis IK-WBC; direct: EE-only IK baseline (thesis Fig. 3.5)",
    )


def _print_summary(report: dict) -> None:
    keys = (
        "robot",
        "controller",
        "fell",
        "joint_limit_violations",
        "ee_tracking_error_mm",
        "stance_foot_drift_mm",
        "halted_ee_drift_mm",
        "com_margin_mm",
        "auto_steps",
        "tick_us",
        "qp_solve_us",
        "deadline_misses",
        "realtime_factor",
        "mocap",
    )
    brief = {k: report[k] for k in keys if k in report}
    brief["strategies"] = " -> ".join(s["name"] for s in report["strategies"])
    print(json.dumps(brief, indent=2, default=float))


def _write_report(path: Path, report: dict) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(report, indent=2, default=float))


def cmd_replay(args: argparse.Namespace) -> int:
    from app.replay import ReplayConfig, ReplayError, run_replay
    from mocap_adapters.bvh import BvhError

    if not args.clip.is_file():
        print(f"lta-console replay: {args.clip}: no such file", file=sys.stderr)
        return 2
    try:
        report = run_replay(
            ReplayConfig(
                clip=args.clip,
                robot=args.robot,
                speed=args.speed,
                controller=args.controller,
                mirror=args.mirror,
                trace=args.trace,
                duration_s=args.duration,
            )
        )
    except (ReplayError, BvhError, KeyError) as exc:
        print(f"lta-console replay: {exc}", file=sys.stderr)
        return 2
    if args.report:
        _write_report(args.report, report)
    _print_summary(report)
    return 0


def _walk_parser(sub: argparse._SubParsersAction) -> None:
    from app.walk import GAIT_CHOICES

    p = sub.add_parser("walk", help="walk the robot headless in MuJoCo (BGS + IK-WBC + estimator)")
    p.add_argument("--robot", default=registry.DEFAULT, help=f"one of {registry.names()}")
    p.add_argument("--gait", default="trot", help=f"one of {', '.join(GAIT_CHOICES)}")
    p.add_argument(
        "--profile",
        default="ramp:0.5:0.25",
        help="ramp:VMAX:ACC (forward, m/s, m/s^2) or a CSV file with t,vx,vy,wz[,gait]",
    )
    p.add_argument("--duration", type=float, default=10.0, help="simulated seconds")
    p.add_argument("--seed", type=int, default=0, help="friction, sensor noise and start-pose seed")
    p.add_argument(
        "--method", default="bio", help="gait transition: hard | linear | bio (Ch. 4) | arbitrary (Ch. 5)"
    )
    p.add_argument(
        "--state",
        dest="state_source",
        default="estimator",
        choices=("estimator", "truth"),
        help="what the controller sees: the state estimator (default) or the simulator's state",
    )
    p.add_argument("--report", type=Path, help="write the report JSON here")
    p.add_argument(
        "--locomotion",
        default="kinematic",
        choices=("kinematic", "lta-m"),
        help="legs: the model-based kinematic walker (default: measures better, see notes) or π_LM",
    )


def cmd_walk(args: argparse.Namespace) -> int:
    from app.velocity_profile import ProfileError, parse
    from app.walk import WalkConfig, WalkError, check, run_walk

    if args.duration <= 0:
        print(f"lta-console walk: --duration must be > 0, got {args.duration}", file=sys.stderr)
        return 2
    cfg = WalkConfig(
        robot=args.robot,
        gait=args.gait,
        duration_s=args.duration,
        seed=args.seed,
        method=args.method,
        state_source=args.state_source,
    )
    try:
        check(cfg)
        if args.locomotion == "lta-m":
            from app.lta_m_walk import run_lta_m_walk

            report = run_lta_m_walk(cfg, parse(args.profile, args.duration))
        else:
            report = run_walk(cfg, parse(args.profile, args.duration))
    except (ProfileError, WalkError, KeyError) as exc:
        print(f"lta-console walk: {exc}", file=sys.stderr)
        return 2
    if args.report:
        _write_report(args.report, report)
    print(json.dumps(report, indent=2, default=float))
    return 0


def cmd_robots(args: argparse.Namespace) -> int:
    for line in registry.summaries():
        print(line)
    return 0


def _load_serve_config(args: argparse.Namespace):
    """ServeConfig from ``--config FILE.toml`` (top-level keys of ServeConfig, a
    ``[teleop]`` table for TeleopConfig), then the CLI flags that were given."""
    import dataclasses
    import tomllib

    from app.service import ServeConfig
    from lta_control.teleop.config import TeleopConfig

    cfg = ServeConfig()
    if args.config is not None:
        try:
            data = tomllib.loads(args.config.read_text())
        except (OSError, tomllib.TOMLDecodeError) as exc:
            raise ValueError(f"{args.config}: {exc}") from exc
        teleop = data.pop("teleop", {})
        known = {f.name for f in dataclasses.fields(ServeConfig)} - {"teleop"}
        tknown = {f.name for f in dataclasses.fields(TeleopConfig)}
        for k in data:
            if k not in known:
                raise ValueError(f"{args.config}: unknown key {k!r}; known: {sorted(known)}")
        for k in teleop:
            if k not in tknown:
                raise ValueError(f"{args.config}: unknown key teleop.{k!r}")
        cfg = dataclasses.replace(cfg, **data, teleop=dataclasses.replace(TeleopConfig(), **teleop))
    for name in ("robot", "backend", "mocap", "mocap_template", "host", "port", "status_port", "duration_s"):
        v = getattr(args, name)
        if v is not None:
            setattr(cfg, name, v)
    if args.no_realtime:
        cfg.realtime = False
    return cfg


def cmd_serve(args: argparse.Namespace) -> int:
    import signal
    import threading

    from app.service import ServiceError
    from app.service_process import ServiceProcess
    from app.status_http import StatusServer

    try:
        cfg = _load_serve_config(args)
    except ValueError as exc:
        print(f"lta-console serve: {exc}", file=sys.stderr)
        return 2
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


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="lta-console", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    sub = parser.add_subparsers(dest="command", required=True)
    _replay_parser(sub)
    _walk_parser(sub)
    from app.lta_m_train import add_parser as _train_parser

    _train_parser(sub)
    from app.lta_m_evaluate import add_parser as _evaluate_parser

    _evaluate_parser(sub)
    sub.add_parser("robots", help="list the robots in the registry")
    s = sub.add_parser("serve", help="start the operator console (MuJoCo in real time + browser UI)")
    s.add_argument("--robot", default=None, help=f"one of {registry.names()} (default {registry.DEFAULT})")
    s.add_argument("--backend", default=None, help="robot backend: mujoco (default; in-process simulation)")
    s.add_argument(
        "--mocap",
        default=None,
        help="virtual (default) | replay:FILE.bvh | axis:HOST:PORT (live Axis BVH broadcast over TCP)",
    )
    s.add_argument(
        "--mocap-template",
        dest="mocap_template",
        default=None,
        help="BVH file with the streamed avatar's hierarchy (axis:, default: the PN-style sample skeleton)",
    )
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
    args = parser.parse_args(argv)
    if hasattr(args, "func"):  # subcommands that live in their own module (train, evaluate)
        return args.func(args)
    handler = {"replay": cmd_replay, "robots": cmd_robots, "serve": cmd_serve, "walk": cmd_walk}[args.command]
    return handler(args)


if __name__ == "__main__":
    sys.exit(main())
