"""``lta-console serve``: the operator console — the 500 Hz loop in its own process, the
browser UI (viser) and the JSON status endpoint; prints the URL."""

from __future__ import annotations

import argparse
import signal
import sys
import threading
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from app.commands.checks import DURATION_S, PORT, TEXT, existing_file, output_dir
from app.commands.common import (
    RECORDINGS,
    add_link_flags,
    add_rerun,
    link_options,
    listen_problem,
    rerun_targets,
    resolve_problem,
)
from app.commands.specs import HOST, MOCAP, ROBOT
from robots import registry

NAME = "serve"


def add_parser(sub: argparse._SubParsersAction) -> None:
    s = sub.add_parser("serve", help="start the operator console (MuJoCo in real time + browser UI)")
    s.add_argument(
        "--robot", type=ROBOT, default=None, help=f"one of {registry.names()} (default {registry.DEFAULT})"
    )
    add_link_flags(s, backend_default=None)
    s.add_argument(
        "--mocap",
        type=MOCAP,
        default=None,
        help="virtual (default) | replay:FILE.bvh | axis:HOST:PORT (live Axis BVH broadcast over TCP) | "
        "axis-udp:[HOST:]PORT (its UDP broadcast, received on HOST, default 127.0.0.1)",
    )
    s.add_argument(
        "--mocap-template",
        dest="mocap_template",
        type=existing_file(str),
        default=None,
        help="BVH file with the streamed avatar's hierarchy (axis:, default: the PN-style sample skeleton)",
    )
    s.add_argument(
        "--calibration",
        type=existing_file(str),
        default=None,
        help="operator calibration TOML (lta-console calibrate)",
    )
    s.add_argument("--host", type=HOST, default=None, help="bind address (default 127.0.0.1)")
    s.add_argument("--port", type=PORT, default=None, help="console port (default 8080)")
    s.add_argument(
        "--status-port",
        dest="status_port",
        type=PORT,
        default=None,
        help="JSON status port (default --port + 1)",
    )
    s.add_argument(
        "--duration", dest="duration_s", type=DURATION_S, default=None, help="stop after S seconds"
    )
    s.add_argument(
        "--config", type=existing_file(Path), default=None, help="TOML file with ServeConfig fields"
    )
    s.add_argument(
        "--no-realtime",
        dest="no_realtime",
        action="store_true",
        help="no SCHED_FIFO, CPU pinning or idle filler; sleep through each tick's slack "
        "(what the tests and CI use; TOML: realtime = false)",
    )
    s.add_argument(
        "--token",
        type=TEXT,
        default=None,
        help="browsers must enter it to command (generated for remote hosts)",
    )
    s.add_argument(
        "--dataset",
        type=output_dir(str),
        default=None,
        help="LeRobot v3.0 dataset DIR for episodes recorded from the console (record panel, "
        "or both hands 'OK' 11000 held 1 s to start / keep, 'three' 10001 to discard)",
    )
    s.add_argument(
        "--task", dest="dataset_task", type=TEXT, default=None, help="task text of recorded episodes"
    )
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


def _flag(args: argparse.Namespace, attr: str, flag: str) -> str:
    """``flag``, and where its value came from when not from the command line."""
    if getattr(args, attr) is not None:
        return flag
    return f"{flag} (from --config {args.config})" if args.config is not None else f"{flag} (default)"


def listen_problems(args: argparse.Namespace, cfg) -> list[str]:
    """Why the console or its status endpoint could not listen where ``cfg`` says, each
    naming its flag; checked before any process or thread starts (viser would otherwise
    fail in its server thread, or move to the next free port unannounced)."""
    port_flag = _flag(args, "port", "--port")
    if isinstance(cfg.port, bool) or not isinstance(cfg.port, int) or not 1 <= cfg.port <= 65535:
        return [f"{port_flag} {cfg.port!r}: a TCP port, 1 to 65535"]
    status_port = cfg.status_port or cfg.port + 1
    if cfg.status_port is None:
        status_flag = "--status-port (default: --port + 1)"
    else:
        status_flag = _flag(args, "status_port", "--status-port")
    ports = ((port_flag, cfg.port), (status_flag, status_port))
    if isinstance(status_port, bool) or not isinstance(status_port, int) or not 1 <= status_port <= 65535:
        return [f"{status_flag} {status_port!r}: a TCP port, 1 to 65535"]
    if cfg.port == status_port:
        return [f"{status_flag} {status_port}: the console's port (--port) already"]
    why = resolve_problem(cfg.host)
    if why is not None:
        return [f"{_flag(args, 'host', '--host')} {cfg.host}: {why}"]
    return [f"{flag} {port}: {why}" for flag, port in ports if (why := listen_problem(cfg.host, port))]


class StartupInterrupt(BaseException):
    """A signal, or a thread that died, while the console's servers were starting. A
    BaseException, as KeyboardInterrupt is: library code's ``except Exception`` lets it by."""


@contextmanager
def startup_guard(stop: threading.Event, failures: list[str]) -> Iterator[None]:
    """While the servers start: SIGINT / SIGTERM set ``stop`` and raise
    :class:`StartupInterrupt`, and so does a thread that dies (described in ``failures``):
    viser's constructor waits, without a timeout, for its server thread to say it listens,
    and would wait forever for one that failed. The signal handlers are restored after."""
    main = threading.main_thread().ident
    assert main is not None

    def on_signal(signum: int, _frame) -> None:
        stop.set()  # seen by the main loop even if the exception below is swallowed
        raise StartupInterrupt(signum)

    def on_thread_failure(a: threading.ExceptHookArgs) -> None:
        name = a.thread.name if a.thread is not None else "a thread"
        failures.append(f"{name} failed: {a.exc_type.__name__}: {a.exc_value}")
        signal.pthread_kill(main, signal.SIGTERM)

    previous = {sig: signal.signal(sig, on_signal) for sig in (signal.SIGINT, signal.SIGTERM)}
    previous_hook, threading.excepthook = threading.excepthook, on_thread_failure
    try:
        yield
    finally:
        threading.excepthook = previous_hook
        for sig, handler in previous.items():
            signal.signal(sig, handler)


def run(args: argparse.Namespace) -> int:
    import faulthandler
    import multiprocessing

    from app.serve.process import ServiceProcess
    from app.serve.service import ServiceError
    from app.sinks.status_http import StatusServer

    try:
        cfg = load_serve_config(args)
    except ValueError as exc:
        print(f"lta-console serve: {exc}", file=sys.stderr)
        return 2
    bad = listen_problems(args, cfg)
    if bad:
        for line in bad:
            print(f"lta-console serve: {line}", file=sys.stderr)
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
    # `kill -USR1 PID` prints every thread's stack to stderr: what a console whose pages
    # stopped updating is doing, without stopping it (the tests do this when a page wait fails)
    faulthandler.register(signal.SIGUSR1, all_threads=True)
    stop = threading.Event()
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda *_: stop.set())
    service, failures = None, []
    try:
        with startup_guard(stop, failures):
            service = ServiceProcess(cfg)  # the 500 Hz loop, in its own process
            from operator_ui.console import Console

            console = Console(service, cfg.host, cfg.port, token=token, recordings=RECORDINGS)
            status = StatusServer(
                cfg.host,
                cfg.status_port or cfg.port + 1,
                lambda: (
                    service.snapshot().to_json()
                    | {
                        "ui_hz": console.ui_hz,
                        "ui": console.health(),
                        "access": console.access(),
                        "clients": console.clients,
                        "timing": service.snapshot().timing,
                        "scheduling": service.scene.scheduling,
                    }
                ),
            )
    except (ServiceError, EOFError) as exc:  # EOFError: the control process died starting
        print(f"lta-console serve: {exc or 'the control process exited while starting'}", file=sys.stderr)
        return 2
    except (OSError, StartupInterrupt) as exc:
        if service is not None:
            service.stop()
        for child in multiprocessing.active_children():  # a control process still starting
            child.kill()
        if failures:
            print(f"lta-console serve: the console did not start: {failures[0]}", file=sys.stderr)
            return 2
        if isinstance(exc, StartupInterrupt):  # a signal: stopped as asked
            print("lta-console: stopped", flush=True)
            return 0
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
    if failures:  # a thread died while starting and something swallowed the interrupt
        print(f"lta-console serve: the console did not start: {failures[0]}", file=sys.stderr)
        return 2
    print("lta-console: stopped", flush=True)
    return 0
