"""Telemetry to Rerun as a sink of the control loop.

The loop's ``on_tick`` only copies the tick into preallocated columns
(:class:`~app.sinks.column_buffer.ColumnBuffer`); a thread takes the filled rows
``rate_hz`` times a second and pipes them to the sender process
(:mod:`app.sinks.rerun_sender`), which sends each entity's rows with one ``send_columns``
call (an ``rr.log`` per value would cost ~3 ms a tick, more than the 2 ms period). Timelines:
``tick`` (sequence) and ``sim_time`` (the controller's clock after the tick, s).

Content: the robot model once (static primitives), body transforms every ``pose_every``
ticks, EE target vs measured, CoM, feet and the support polygon (world frame, m); time
series of tracking error (mm), tick and QP time (µs), QP failures, strategy index, both
hands' codes (5-bit numbers, thumb = bit 4, -1 = none), foot forces (N), the operator's
right hand (hip frame, m) and any caller-given extras (``walk``: commanded and measured
velocity, gait phase). Strategy changes go to a text log.

:meth:`RerunSink.close` sends what is left and has the sender flush and disconnect (a
``.rrd`` gets its footer only then): call it on every exit path (the entry points do, in
``finally``); if this process dies, the sender closes the recording at the pipe's end.
"""

from __future__ import annotations

import multiprocessing as mp
import threading
from collections import deque
from collections.abc import Callable, Sequence

import numpy as np

from app.backends.base import Backend
from app.loop.runner import TickRecord
from app.sinks import rerun_sender
from app.sinks.column_buffer import ColumnBuffer
from app.sinks.helper_process import leave_the_loop_alone, spawning_off_the_loop
from app.sinks.rerun_target import RerunConfig, RerunTarget, RerunTargetError

__all__ = ["RerunConfig", "RerunSink"]
from lta_control.teleop.strategy_id import StrategyId
from lta_control.teleop.tick_record import TeleopTick
from lta_control.types import OperatorFrame
from robots.description import FOOT_ORDER

STRATEGIES = tuple(s.value for s in StrategyId)


def _code_number(code: tuple[int, ...] | None) -> float:
    if code is None:
        return -1.0
    return float(sum(d << (4 - i) for i, d in enumerate(code)))


class RerunSink:
    """Buffers each tick and sends it to Rerun from a thread (see module docstring).

    extras: ``f(rec) -> (k,) array`` of extra scalars per tick; ``extra_groups`` names
    consecutive runs of them, ``(name, size)``, each logged as ``plots/extras/<name>``.
    """

    def __init__(
        self,
        targets: Sequence[RerunTarget],
        backend: Backend,
        dt: float,
        cfg: RerunConfig | None = None,
        extras: Callable[[TickRecord], np.ndarray] | None = None,
        extra_groups: Sequence[tuple[str, int]] = (),
    ) -> None:
        self.cfg = cfg = cfg or RerunConfig()
        self.backend, self.dt = backend, dt
        self.extras, self.extra_groups = extras, tuple(extra_groups)
        n_extra = sum(k for _, k in self.extra_groups)
        sc = backend.scene()
        self.body_names = sc.body_names
        nb = len(sc.body_names)
        self.buf = ColumnBuffer(
            {
                "tick": (),
                "t": (),
                "scalars": (6,),  # tick_us, qp_us, qp_failed, ee_err_mm, strategy, 0
                "codes": (2,),
                "ee_target": (3,),
                "ee": (3,),
                "com": (3,),
                "feet": (4, 3),
                "stance": (4,),
                "foot_force": (4,),
                "hand": (3,),
                "extras": (max(1, n_extra),),
                "body_pos": (nb, 3),
                "body_quat": (nb, 4),
            },
            cfg.capacity,
        )
        self._events: deque[tuple[int, float, str]] = deque()
        self.tick_offset, self.time_offset = 0, 0.0
        self._last_strategy: str | None = None
        self.dropped_batches = 0
        desc = getattr(backend, "desc", None)  # a robot description: its URDF meshes in the view
        robot = getattr(desc, "name", None)
        ctx = mp.get_context("spawn")
        self._conn, child = ctx.Pipe(duplex=True)
        self._proc = ctx.Process(
            target=rerun_sender.serve,
            args=(child, tuple(targets), cfg, sc, self.extra_groups, self.buf.layout, self.buf.width, robot),
            name="lta-rerun",
            daemon=False,  # it must outlive a crash of ours long enough to write the footer
        )
        with spawning_off_the_loop():
            self._proc.start()
        child.close()
        if not self._conn.poll(cfg.start_timeout_s):
            self._proc.kill()
            raise RerunTargetError("the Rerun sender process did not start")
        kind, payload = self._conn.recv()
        if kind == "error":
            self._proc.join(5.0)
            raise RerunTargetError(f"rerun: {payload}")
        self.lines: list[str] = payload
        self._stop = threading.Event()
        self._closed = False
        self._thread = threading.Thread(target=self._run, name="rerun-sender", daemon=True)
        self._thread.start()

    # -- loop side -------------------------------------------------------------------------
    def on_tick(self, rec: TickRecord) -> bool:
        slot = self.buf.begin_row()
        if slot is None:
            return False
        cols, i = slot
        try:
            t = rec.t + self.dt + self.time_offset
            cols["tick"][i] = rec.i + self.tick_offset
            cols["t"][i] = t
            a = rec.after
            if a.foot_force is not None:
                cols["foot_force"][i] = a.foot_force
            tick = rec.info
            sc = cols["scalars"][i]
            if isinstance(tick, TeleopTick):
                ee = tick.ee_measured
                tgt = tick.ee_target
                err = float(np.linalg.norm(tgt - ee)) * 1e3 if tgt is not None and ee is not None else np.nan
                sc[:] = (tick.tick_us, tick.qp_us, float(tick.qp_failed), err, 0.0, 0.0)
                try:
                    sc[4] = STRATEGIES.index(tick.strategy)
                except ValueError:
                    sc[4] = -1
                cols["codes"][i] = (_code_number(tick.left_code), _code_number(tick.right_code))
                cols["ee"][i] = np.nan if ee is None else ee
                cols["ee_target"][i] = np.nan if tgt is None else tgt
                cols["com"][i] = np.nan if tick.com_measured is None else tick.com_measured
                feet = tick.feet_measured
                for k, name in enumerate(FOOT_ORDER):
                    cols["feet"][i, k] = np.nan if feet is None or name not in feet else feet[name]
                    cols["stance"][i, k] = name in tick.stance
                if tick.strategy != self._last_strategy:
                    self._last_strategy = tick.strategy
                    self._events.append((rec.i + self.tick_offset, t, tick.strategy))
            else:
                sc[:] = np.nan
                cols["codes"][i] = np.nan
                cols["ee"][i] = cols["ee_target"][i] = cols["com"][i] = np.nan
                cols["feet"][i] = np.nan
                cols["stance"][i] = a.foot_contact
            cmd = rec.command
            hand = cmd.right_hand if isinstance(cmd, OperatorFrame) else None
            cols["hand"][i] = np.nan if hand is None else hand.position
            if self.extras is not None:
                cols["extras"][i] = self.extras(rec)
            if (rec.i + self.tick_offset) % self.cfg.pose_every == 0:
                poses = self.backend.body_poses()
                cols["body_pos"][i] = poses.pos
                cols["body_quat"][i] = poses.quat_wxyz[:, [1, 2, 3, 0]]
        finally:
            self.buf.end_row()
        return False

    # -- forwarding thread ------------------------------------------------------------------
    def _run(self) -> None:
        # A thread inherits the loop thread's SCHED_FIFO and CPU: at equal real-time priority
        # on one CPU it would hold the loop off until it sleeps again.
        leave_the_loop_alone(nice=0)
        period = 1.0 / self.cfg.rate_hz
        while not self._stop.wait(period):
            self._forward()

    def _forward(self) -> None:
        rows, n = self.buf.take_packed()
        events = []
        while self._events:
            events.append(self._events.popleft())
        if n or events:
            try:
                # A small header, then the rows as raw bytes: pickling the columns here held
                # the GIL against the loop (work p99 +28 % with Rerun on, bench/record_overhead.py).
                self._conn.send(("rows", n, events))
                self._conn.send_bytes(rows)
            except (BrokenPipeError, OSError):
                self.dropped_batches += 1

    def rebind(self, backend: Backend, tick_offset: int, time_offset: float) -> None:
        """Follow another run of the same robot (the next recorded episode, on a fresh
        simulation) on the same recording, its ticks and time after the last run's."""
        self.backend, self.tick_offset, self.time_offset = backend, tick_offset, time_offset
        self._last_strategy = None

    def close(self, timeout: float = 120.0) -> None:
        """Send what is left; the sender flushes and disconnects (idempotent)."""
        if self._closed:
            return
        self._closed = True
        self._stop.set()
        self._thread.join()
        self._forward()
        try:
            self._conn.send(("close",))
            if self._conn.poll(timeout):
                self._conn.recv()
        except (EOFError, OSError):
            pass
        self._proc.join(timeout)
        if self._proc.is_alive():
            self._proc.kill()

    @property
    def dropped(self) -> int:
        return self.buf.dropped
