"""``lta-console``: command-line entry point.

Subcommands:
    replay FILE.bvh   drive the simulated robot from a recorded clip, headless, print/write a report
    robots            list the robots in the registry
    walk              walk the simulated robot headless (gait scheduler, estimator, metrics)
    record            record teleoperated episodes into a LeRobot v3.0 dataset, headless
    dataset           check a dataset, or replay an episode's actions (app/dataset/commands.py)
    serve             start the operator console: MuJoCo in real time, browser UI, prints the URL
    calibrate         record an operator's open hands and fists, write a calibration TOML
    mocap-serve       stream a BVH file like the Axis software (TCP server / UDP sender)
    robot-sim         the MuJoCo robot as its own process behind Zenoh (what --backend zenoh drives)
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from robots import registry

RECORDINGS = Path(__file__).resolve().parents[1] / "recordings"
SAMPLE_CLIP = RECORDINGS / "sample_all_strategies.bvh"


def _add_rerun(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--rerun",
        action="append",
        metavar="spawn|serve[=PORT]|connect=URL|save=PATH.rrd",
        help="stream telemetry to Rerun (repeatable; app/sinks/rerun_target.py)",
    )


def _rerun_targets(args: argparse.Namespace, command: str):
    """The parsed ``--rerun`` values; SIGTERM then exits through ``finally`` blocks (so a
    recording is closed with its footer), as SIGINT does."""
    import signal

    from app.sinks.rerun_target import RerunTargetError, parse_targets

    try:
        targets = parse_targets(args.rerun)
    except RerunTargetError as exc:
        print(f"lta-console {command}: {exc}", file=sys.stderr)
        raise SystemExit(2) from exc
    if targets:
        signal.signal(signal.SIGTERM, lambda *_: sys.exit(143))
    return targets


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
    p.add_argument("--calibration", type=Path, help="operator calibration TOML (lta-console calibrate)")
    p.add_argument(
        "--controller",
        choices=("wbc", "direct"),
        default="wbc",
        help="wbc: thesis IK-WBC; direct: EE-only IK baseline (thesis Fig. 3.5)",
    )
    _add_rerun(p)
    _link_flags(p)


def _link_flags(p: argparse.ArgumentParser, backend_default: str | None = "mujoco") -> None:
    """--backend, --connect / --listen, --zenoh-config, --robot-id, --view-only (issue 13)."""
    p.add_argument(
        "--backend", default=backend_default, help="mujoco (in-process simulation) | zenoh (robot over Zenoh)"
    )
    p.add_argument("--connect", action="append", default=[], help="Zenoh endpoint, e.g. tcp/127.0.0.1:7447")
    p.add_argument("--listen", action="append", default=[], help="Zenoh endpoint to listen on")
    p.add_argument("--zenoh-config", dest="zenoh_config", type=Path, help="Zenoh JSON5 configuration file")
    p.add_argument("--robot-id", dest="robot_id", help="key prefix lta/<robot_id>/ (default: --robot)")
    p.add_argument("--view-only", dest="view_only", action="store_true", help="watch, never claim control")
    p.add_argument(
        "--stale-ms",
        dest="stale_ms",
        type=float,
        default=100.0,
        help="robot state older than this: hold (TS0)",
    )


def _link_options(args: argparse.Namespace):
    from app.backends.options import BackendOptions

    return BackendOptions(
        connect=tuple(args.connect),
        listen=tuple(args.listen),
        zenoh_config=args.zenoh_config,
        view_only=args.view_only,
        robot_id=args.robot_id,
        stale_s=args.stale_ms * 1e-3,
    )


def _robot_sim_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("robot-sim", help="the MuJoCo robot in real time behind Zenoh (the robot side)")
    p.add_argument("--robot", default=registry.DEFAULT, help=f"one of {registry.names()}")
    p.add_argument("--robot-id", dest="robot_id", help="key prefix lta/<robot_id>/ (default: --robot)")
    p.add_argument("--listen", action="append", default=[], help="Zenoh endpoint (tcp/127.0.0.1:7447)")
    p.add_argument("--zenoh-config", dest="zenoh_config", help="Zenoh JSON5 configuration file")
    p.add_argument("--status-port", dest="status_port", type=int, help="serve GET /state on 127.0.0.1:P")
    p.add_argument("--watchdog-ms", dest="watchdog_ms", type=float, default=50.0, help="run -> damping after")
    p.add_argument("--rate", type=float, default=1000.0, help="PD loop and state rate, Hz")


def cmd_robot_sim(args: argparse.Namespace) -> int:
    from app.backends.zenoh_session import LinkConfigError
    from app.robot.robot_sim import RobotSimConfig, run_robot_sim

    try:
        return run_robot_sim(
            RobotSimConfig(
                robot=args.robot,
                robot_id=args.robot_id,
                listen=tuple(args.listen) or ("tcp/127.0.0.1:7447",),
                zenoh_config=args.zenoh_config,
                status_port=args.status_port,
                watchdog_ms=args.watchdog_ms,
                rate_hz=args.rate,
            )
        )
    except (LinkConfigError, KeyError, ValueError) as exc:
        print(f"lta-console robot-sim: {exc}", file=sys.stderr)
        return 2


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
        "backend",
        "link",
        "paced",
    )
    brief = {k: report[k] for k in keys if k in report}
    brief["strategies"] = " -> ".join(s["name"] for s in report["strategies"])
    print(json.dumps(brief, indent=2, default=float))


def _write_report(path: Path, report: dict) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(report, indent=2, default=float))


def cmd_replay(args: argparse.Namespace) -> int:
    from app.backends.registry import UnknownBackendError
    from app.replay import ReplayConfig, ReplayError, run_replay
    from lta_control.errors import LtaError
    from mocap_adapters.bvh import BvhError

    if not args.clip.is_file():
        print(f"lta-console replay: {args.clip}: no such file", file=sys.stderr)
        return 2
    rerun = _rerun_targets(args, "replay")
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
                rerun=rerun,
                calibration=args.calibration,
                backend=args.backend,
                link=_link_options(args),
            )
        )
    except (ReplayError, BvhError, KeyError, UnknownBackendError, LtaError) as exc:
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
    _add_rerun(p)
    _link_flags(p)


def cmd_walk(args: argparse.Namespace) -> int:
    from app.velocity_profile import ProfileError, parse
    from app.walk import WalkConfig, WalkError, check, run_walk
    from lta_control.errors import LtaError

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
        rerun=_rerun_targets(args, "walk"),
        backend=args.backend,
        link=_link_options(args),
    )
    try:
        check(cfg)
        report = run_walk(cfg, parse(args.profile, args.duration))
    except (ProfileError, WalkError, KeyError, LtaError) as exc:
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

    from app.serve_input import MocapFilterConfig
    from app.service import ServeConfig
    from lta_control.teleop.config import TeleopConfig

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
        tknown = {f.name for f in dataclasses.fields(TeleopConfig)}
        for k in data:
            if k not in known:
                raise ValueError(f"{args.config}: unknown key {k!r}; known: {sorted(known)}")
        for k in teleop:
            if k not in tknown:
                raise ValueError(f"{args.config}: unknown key teleop.{k!r}")
        cfg = dataclasses.replace(cfg, **data, teleop=dataclasses.replace(TeleopConfig(), **teleop))
    if args.rerun:
        cfg.rerun = tuple(args.rerun)
    names = ("robot", "backend", "mocap", "mocap_template", "calibration", "host", "port", "status_port")
    for name in (*names, "duration_s"):
        v = getattr(args, name)
        if v is not None:
            setattr(cfg, name, v)
    if args.no_realtime:
        cfg.realtime = False
    cfg.link = _link_options(args)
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
    _rerun_targets(args, "serve")  # checked here; the control process opens the stream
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


def _calibrate_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("calibrate", help="record open hands and fists, write an operator calibration TOML")
    p.add_argument(
        "--mocap", required=True, help="replay:FILE.bvh | axis:HOST:PORT (timed prompts, 3 s each)"
    )
    p.add_argument("--open", dest="open_w", help="A:B seconds of the clip where both hands are open")
    p.add_argument("--fist", dest="fist_w", help="C:D seconds of the clip where both hands are fists")
    p.add_argument("--out", type=Path, required=True, help="calibration TOML to write")
    p.add_argument(
        "--mocap-template", dest="mocap_template", type=Path, help="live: the avatar's BVH hierarchy"
    )


def _mocap_serve_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("mocap-serve", help="stream a BVH file like Axis Neuron (TCP server or UDP sender)")
    p.add_argument("clip", type=Path, help="BVH file to stream")
    p.add_argument("--tcp", type=int, help="listen on this TCP port (0: any free port, printed)")
    p.add_argument("--udp", help="send datagrams to HOST:PORT")
    p.add_argument("--format", choices=("string", "binary"), default="string", help="Axis record format")
    p.add_argument("--loop", action="store_true", help="start again after the last frame")
    p.add_argument("--speed", type=float, default=1.0, help="clip seconds per second")
    p.add_argument("--host", default="127.0.0.1", help="TCP bind address (default 127.0.0.1)")
    p.add_argument("--datagram-bytes", dest="datagram_bytes", type=int, help="UDP: split records at N bytes")


def cmd_mocap_serve(args: argparse.Namespace) -> int:
    from app.mocap_serve import main as mocap_serve

    return mocap_serve(args)


def cmd_calibrate(args: argparse.Namespace) -> int:
    from app.calibrate import run, summary
    from app.calibration import CalibrationError

    try:
        cal = run(args.mocap, args.open_w, args.fist_w, args.out, args.mocap_template)
    except CalibrationError as exc:
        print(f"lta-console calibrate: {exc}", file=sys.stderr)
        return 2
    print(summary(cal))
    print(f"wrote {args.out}")
    return 0


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="lta-console", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    sub = parser.add_subparsers(dest="command", required=True)
    _replay_parser(sub)
    _walk_parser(sub)
    _calibrate_parser(sub)
    _mocap_serve_parser(sub)
    _robot_sim_parser(sub)
    sub.add_parser("robots", help="list the robots in the registry")
    s = sub.add_parser("serve", help="start the operator console (MuJoCo in real time + browser UI)")
    s.add_argument("--robot", default=None, help=f"one of {registry.names()} (default {registry.DEFAULT})")
    _link_flags(s, backend_default=None)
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
    _add_rerun(s)
    from app.dataset import commands as dataset_commands

    dataset_commands.add_parsers(sub, _add_rerun)
    args = parser.parse_args(argv)
    if args.command == "record":
        return dataset_commands.cmd_record(args, _rerun_targets(args, "record"))
    if args.command == "dataset":
        return dataset_commands.cmd_dataset(args)
    handler = {
        "replay": cmd_replay,
        "robots": cmd_robots,
        "serve": cmd_serve,
        "walk": cmd_walk,
        "calibrate": cmd_calibrate,
        "mocap-serve": cmd_mocap_serve,
        "robot-sim": cmd_robot_sim,
    }[args.command]
    return handler(args)


if __name__ == "__main__":
    sys.exit(main())
