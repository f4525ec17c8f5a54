"""The control loop in its own process, so the UI never shares its GIL.

With the loop as a thread next to viser's server and the redraw thread, 10 % of the
2 ms deadlines were missed with no browser and 39 % with one (bench/serve_loop.py,
2-core machine): every UI message is Python work that holds the interpreter. Here
the child process runs :class:`~app.serve.service.ControlService` in its main thread; the
parent gets static scene data once, then snapshots through a pipe that a reader
thread drains (the loop never blocks on a slow parent), and sends commands on a
queue that a thread in the child forwards to ``ControlService.submit``.
"""

from __future__ import annotations

import multiprocessing as mp
import os
import queue
import threading
from dataclasses import dataclass

from app.backends.base import SceneDescription
from app.loop.heap import SERVE_THRESHOLDS, real_time_heap
from app.serve import idle_filler
from app.serve.service import TUNABLE, ControlService, ServeConfig, ServiceError
from app.serve.snapshot import Snapshot


@dataclass(frozen=True)
class SceneInfo:
    """What the console needs once: the robot's bodies to draw and a few settings."""

    scene: SceneDescription  # bodies (= URDF links, meshes looked up by name) and primitives
    has_replay: bool
    mu_position: float
    robot: str
    scheduling: str
    tunables: dict  # initial values of service.TUNABLE
    dataset_task: str = "teleoperation"  # the record panel's initial task text


def _realtime_priority() -> str:
    """Give the loop process real-time scheduling where allowed (root / CAP_SYS_NICE).

    On the 2-core test machine a headless Chromium rendering WebGL in software took
    the CPU from the loop: 36 % of deadlines missed at normal priority. SCHED_FIFO
    lets the loop preempt it; the loop sleeps ~75 % of each tick, so nothing starves.
    """
    try:
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(10))
        return "SCHED_FIFO 10"
    except (AttributeError, PermissionError, OSError):
        pass
    try:
        os.nice(-10)
        return "nice -10"
    except (AttributeError, PermissionError, OSError):
        return "normal (no permission for real-time scheduling)"


def _loop_cpus() -> tuple[set[int], set[int]] | None:
    """(loop CPU, console CPUs) when this process may use ≥ 2 CPUs, else None."""
    try:
        cpus = sorted(os.sched_getaffinity(0))
    except (AttributeError, OSError):
        return None
    return ({cpus[-1]}, set(cpus[:-1])) if len(cpus) >= 2 else None


def _split(cfg: ServeConfig) -> tuple[set[int], set[int]] | None:
    """The CPU split this configuration asks for (None: no pinning)."""
    return _loop_cpus() if cfg.realtime and cfg.pin_cpus else None


def _child(cfg: ServeConfig, commands: mp.Queue, snapshots, ready) -> None:
    split = _split(cfg)
    # Spawned before this process turns SCHED_FIFO (and at SCHED_OTHER explicitly), pinned.
    filler = idle_filler.start(min(split[0])) if split is not None and cfg.idle_filler else None
    try:
        _serve(cfg, commands, snapshots, ready, split, filler is not None)
    finally:
        if filler is not None:
            filler.stop()


def _serve(cfg: ServeConfig, commands: mp.Queue, snapshots, ready, split, filled: bool) -> None:
    scheduling = _realtime_priority() if cfg.realtime else "normal (real-time off: sleeps through the slack)"
    if split is not None:
        # The loop gets a CPU of its own: the console's Python and a browser on the same
        # machine then never take it between two ticks (the parent pins itself to the rest).
        os.sched_setaffinity(0, split[0])
        scheduling += f", CPU {min(split[0])}" + (", idle filler" if filled else "")
    try:
        svc = ControlService(cfg)
    except Exception as exc:  # reported to the parent, which exits non-zero
        ready.send(("error", str(exc)))
        return
    ready.send(
        (
            "ready",
            SceneInfo(
                svc.backend.scene(),
                svc.input.replay is not None,
                svc.ctl.config.mu_position,
                svc.desc.name,
                scheduling,
                {k: getattr(svc.ctl.config, k) for k in TUNABLE},
                cfg.dataset_task,
            ),
        )
    )
    svc.on_publish = snapshots.send

    parent = os.getppid()

    def forward() -> None:
        while True:
            try:
                kind, value = commands.get(timeout=0.5)
            except queue.Empty:
                if os.getppid() != parent:  # the parent died without stopping us: stop too
                    svc.stop(timeout=0.0)
                    return
                continue
            if kind == "stop":
                svc.stop(timeout=0.0)
                return
            svc.submit(kind, value)

    threading.Thread(target=forward, name="commands", daemon=True).start()
    with real_time_heap(SERVE_THRESHOLDS):  # no full collection mid-tick (app.loop.heap)
        svc.run_here()
    snapshots.send(None)  # end of stream


class ServiceProcess:
    """Parent-side handle: ``submit``, ``snapshot``, ``running``, ``stop``; ``scene`` info."""

    def __init__(self, cfg: ServeConfig, start_timeout: float = 120.0) -> None:
        ctx = mp.get_context("spawn")
        self._commands: mp.Queue = ctx.Queue()
        recv, send = ctx.Pipe(duplex=False)
        ready_recv, ready_send = ctx.Pipe(duplex=False)
        self._proc = ctx.Process(
            # Not a daemon: its sinks start helper processes (Rerun sender, video encoder),
            # which a daemonic process may not have; stop() ends it, and it stops by itself
            # when this process dies (see _serve).
            target=_child,
            args=(cfg, self._commands, send, ready_send),
            name="lta-control",
            daemon=False,
        )
        self._proc.start()
        send.close()
        ready_send.close()
        if not ready_recv.poll(start_timeout):
            self._proc.kill()
            raise ServiceError("the control process did not start")
        kind, payload = ready_recv.recv()
        if kind == "error":
            self._proc.join(5)
            raise ServiceError(payload)
        self.scene: SceneInfo = payload
        split = _split(cfg)
        if split is not None:
            os.sched_setaffinity(0, split[1])  # the console (viser, redraw) off the loop's CPU
        self._recv = recv
        self._latest: Snapshot | None = None
        self._have = threading.Event()
        self._reader = threading.Thread(target=self._read, name="snapshots", daemon=True)
        self._reader.start()
        if not self._have.wait(start_timeout):
            raise ServiceError("the control process published no state")

    def _read(self) -> None:
        while True:
            try:
                snap = self._recv.recv()
            except (EOFError, OSError):
                return
            if snap is None:
                return
            self._latest = snap
            self._have.set()

    def submit(self, kind: str, value: object = None) -> None:
        self._commands.put((kind, value))

    def snapshot(self) -> Snapshot:
        assert self._latest is not None
        return self._latest

    @property
    def running(self) -> bool:
        return self._proc.is_alive()

    def stop(self, timeout: float = 2.0) -> None:
        if self._proc.is_alive():
            self._commands.put(("stop", None))
            self._proc.join(timeout)
        if self._proc.is_alive():
            self._proc.kill()
            self._proc.join(1.0)
        self._reader.join(1.0)
