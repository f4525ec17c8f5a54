"""Telemetry to Rerun as a sink of the control loop.

The loop's ``on_tick`` only copies the tick into preallocated columns
(:class:`~app.sinks.column_buffer.ColumnBuffer`); a sender thread takes the filled rows
``rate_hz`` times a second and sends each entity's rows with one ``send_columns`` call
(an ``rr.log`` per value would cost ~3 ms a tick, more than the 2 ms period). Timelines:
``tick`` (sequence) and ``sim_time`` (the controller's clock after the tick, s).

Content: the robot model once (static primitives), body transforms every ``pose_every``
ticks, EE target vs measured, CoM, feet and the support polygon (world frame, m); time
series of tracking error (mm), tick and QP time (µs), QP failures, strategy index, both
hands' codes (5-bit numbers, thumb = bit 4, -1 = none), foot forces (N), the operator's
right hand (hip frame, m) and any caller-given extras (``walk``: commanded and measured
velocity, gait phase). Strategy changes go to a text log.

:meth:`RerunSink.close` sends what is left, flushes and disconnects (a ``.rrd`` gets its
footer only then): call it on every exit path (the entry points do, in ``finally``).
"""

from __future__ import annotations

import threading
from collections import deque
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
import rerun as rr

from app.backends.base import Backend
from app.loop.runner import TickRecord
from app.sinks import rerun_scene as scene
from app.sinks.column_buffer import ColumnBuffer
from app.sinks.rerun_target import RerunTarget
from lta_control.teleop.strategy_id import StrategyId
from lta_control.teleop.tick_record import TeleopTick
from lta_control.types import OperatorFrame
from robots.description import FOOT_ORDER

STRATEGIES = tuple(s.value for s in StrategyId)


@dataclass
class RerunConfig:
    """rate_hz: sends per second (10-50). pose_every: ticks between body transforms.
    capacity: rows buffered between two sends (beyond: dropped and counted).
    web_port: the web viewer's port for ``serve`` targets."""

    rate_hz: float = 20.0
    pose_every: int = 10
    capacity: int = 2048
    web_port: int = 9090
    app_id: str = "lta-console"


def _code_number(code: tuple[int, ...] | None) -> float:
    if code is None:
        return -1.0
    return float(sum(d << (4 - i) for i, d in enumerate(code)))


def open_stream(targets: Sequence[RerunTarget], cfg: RerunConfig) -> tuple[rr.RecordingStream, list[str]]:
    """A recording stream to every target; returns it and lines to print (URLs)."""
    rec = rr.RecordingStream(cfg.app_id)
    sinks: list = []
    lines: list[str] = []
    for t in targets:
        if t.kind == "save":
            assert t.path is not None
            t.path.parent.mkdir(parents=True, exist_ok=True)
            sinks.append(rr.FileSink(str(t.path)))
        elif t.kind == "connect":
            sinks.append(rr.GrpcSink(t.url))
        elif t.kind == "spawn":
            rr.spawn(port=t.port, connect=False)
            sinks.append(rr.GrpcSink(f"rerun+http://127.0.0.1:{t.port}/proxy"))
        else:  # serve: a gRPC server in this process, bound to loopback, plus the web viewer
            server = rr.GrpcServerSink(bind_ip="127.0.0.1", port=t.port)
            sinks.append(server)
            rr.serve_web_viewer(web_port=cfg.web_port, open_browser=False, connect_to=server.uri)
            lines.append(
                f"rerun: gRPC {server.uri}; web viewer http://127.0.0.1:{cfg.web_port}/?url={server.uri}"
            )
    rec.set_sinks(*sinks, default_blueprint=scene.blueprint())
    return rec, lines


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
        self.rec, self.lines = open_stream(targets, cfg)
        scene.log_robot_model(self.rec, sc)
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

    # -- sender thread ---------------------------------------------------------------------
    def _run(self) -> None:
        period = 1.0 / self.cfg.rate_hz
        while not self._stop.wait(period):
            self._send()

    def _send(self) -> None:
        cols, n = self.buf.take()
        events = []
        while self._events:
            events.append(self._events.popleft())
        if events:
            ticks, ts, names = zip(*events, strict=True)
            self.rec.send_columns(
                scene.STRATEGY_LOG,
                [rr.TimeColumn("tick", sequence=ticks), rr.TimeColumn("sim_time", duration=ts)],
                rr.TextLog.columns(text=[f"strategy {s}" for s in names]),
            )
        if n == 0:
            return
        c = {k: v[:n] for k, v in cols.items()}
        idx = [
            rr.TimeColumn("tick", sequence=c["tick"].astype(np.int64)),
            rr.TimeColumn("sim_time", duration=c["t"]),
        ]
        send = self.rec.send_columns
        p = scene.PLOTS
        sc = c["scalars"]
        for j, name in enumerate(("timing/tick_us", "timing/qp_us", "qp/failed", "errors/ee_mm")):
            send(f"{p}/{name}", idx, rr.Scalars.columns(scalars=sc[:, j]))
        send(f"{p}/teleop/strategy", idx, rr.Scalars.columns(scalars=sc[:, 4]))
        send(f"{p}/teleop/codes", idx, rr.Scalars.columns(scalars=c["codes"].ravel()).partition([2] * n))
        send(f"{p}/foot_force", idx, rr.Scalars.columns(scalars=c["foot_force"].ravel()).partition([4] * n))
        send(
            f"{p}/operator/right_hand", idx, rr.Scalars.columns(scalars=c["hand"].ravel()).partition([3] * n)
        )
        j = 0
        for name, k in self.extra_groups:
            vals = c["extras"][:, j : j + k]
            send(f"{p}/extras/{name}", idx, rr.Scalars.columns(scalars=vals.ravel()).partition([k] * n))
            j += k
        send(scene.EE_TARGET, idx, rr.Points3D.columns(positions=c["ee_target"]))
        send(scene.EE_MEASURED, idx, rr.Points3D.columns(positions=c["ee"]))
        send(scene.COM, idx, rr.Points3D.columns(positions=c["com"]))
        send(scene.FEET, idx, rr.Points3D.columns(positions=c["feet"].reshape(-1, 3)).partition([4] * n))
        self._send_support(idx, c, n)
        rows = np.flatnonzero(c["tick"].astype(np.int64) % self.cfg.pose_every == 0)
        if rows.size:
            pidx = [rr.TimeColumn("tick", sequence=c["tick"][rows].astype(np.int64)),
                    rr.TimeColumn("sim_time", duration=c["t"][rows])]  # fmt: skip
            for b, name in enumerate(self.body_names):
                send(
                    scene.body_path(name),
                    pidx,
                    rr.Transform3D.columns(
                        translation=c["body_pos"][rows, b], quaternion=c["body_quat"][rows, b]
                    ),
                )

    def _send_support(self, idx: list, c: dict[str, np.ndarray], n: int) -> None:
        """The stance feet as a closed ground polygon per row (none without feet)."""
        strips, lengths = [], []
        for r in range(n):
            sel = c["stance"][r] > 0.5
            pts = c["feet"][r][sel]
            if len(pts) < 2 or np.isnan(pts).any():
                lengths.append(0)
                continue
            ctr = pts[:, :2].mean(axis=0)
            order = np.argsort(np.arctan2(pts[:, 1] - ctr[1], pts[:, 0] - ctr[0]))
            ring = pts[order]
            ring = np.vstack([ring, ring[:1]])
            ring[:, 2] = 0.0
            strips.append(ring)
            lengths.append(1)
        self.rec.send_columns(scene.SUPPORT, idx, rr.LineStrips3D.columns(strips=strips).partition(lengths))

    def rebind(self, backend: Backend, tick_offset: int, time_offset: float) -> None:
        """Follow another run of the same robot (the next recorded episode, on a fresh
        simulation) on the same recording, its ticks and time after the last run's."""
        self.backend, self.tick_offset, self.time_offset = backend, tick_offset, time_offset
        self._last_strategy = None

    def close(self) -> None:
        """Send what is left, flush and disconnect (idempotent)."""
        if self._closed:
            return
        self._closed = True
        self._stop.set()
        self._thread.join()
        self._send()
        self.rec.flush()
        self.rec.disconnect()

    @property
    def dropped(self) -> int:
        return self.buf.dropped
