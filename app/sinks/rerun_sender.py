"""The Rerun side of the telemetry, in a process of its own.

:class:`~app.sinks.rerun_sink.RerunSink` buffers the loop's ticks and hands the filled
columns down a pipe 20 times a second; this process owns the ``RecordingStream``, logs the
robot model once and turns each batch into one ``send_columns`` call per entity. Building
Rerun's columns costs ~60 ms of Python a batch; in the loop's process that time held the
GIL against the loop. The process ignores SIGINT (the terminal sends it to the whole
group) and closes the recording (footer included) when told to or when the pipe ends, so
a ``.rrd`` stays valid even if the recording process is killed.
"""

from __future__ import annotations

import contextlib
import signal
from collections.abc import Sequence

import numpy as np
import rerun as rr

from app.backends.base import SceneDescription
from app.sinks import rerun_scene as scene
from app.sinks.column_buffer import Layout, unpack
from app.sinks.helper_process import leave_the_loop_alone
from app.sinks.rerun_target import RerunConfig, RerunTarget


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


class RerunSender:
    """Sends batches of rows to a recording (see module docstring)."""

    def __init__(
        self,
        targets: Sequence[RerunTarget],
        cfg: RerunConfig,
        sc: SceneDescription,
        extra_groups: Sequence[tuple[str, int]],
    ) -> None:
        self.cfg, self.body_names, self.extra_groups = cfg, sc.body_names, tuple(extra_groups)
        # Only bodies with shapes move in the view (massless frames draw nothing): each
        # body is one send_columns call, ~0.6 ms of Python.
        self.drawn = sorted({p.body for p in sc.primitives})
        self.sc = sc
        self.rec, self.lines = open_stream(targets, cfg)

    def send(self, cols: dict[str, np.ndarray], n: int, events: list) -> None:
        """Rows ``0..n-1`` of ``cols`` and the strategy changes ``events`` (tick, t, name)."""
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
        rows = np.flatnonzero(c["tick"].astype(np.int64) % self.cfg.pose_every == 0)
        if rows.size:
            pidx = [rr.TimeColumn("tick", sequence=c["tick"][rows].astype(np.int64)),
                    rr.TimeColumn("sim_time", duration=c["t"][rows])]  # fmt: skip
            self._send_support(pidx, c, rows)
            force = np.zeros((rows.size, 4, 3))
            force[:, :, 2] = np.nan_to_num(c["foot_force"][rows]) * scene.CONTACT_M_PER_N
            force[np.isnan(c["feet"][rows]).any(axis=2)] = 0.0  # no foot position: no arrow
            send(
                scene.CONTACTS,
                pidx,
                rr.Arrows3D.columns(
                    origins=np.nan_to_num(c["feet"][rows]).reshape(-1, 3), vectors=force.reshape(-1, 3)
                ).partition([4] * rows.size),
            )
            for b in self.drawn:
                send(
                    scene.body_path(self.body_names[b]),
                    pidx,
                    rr.Transform3D.columns(
                        translation=c["body_pos"][rows, b], quaternion=c["body_quat"][rows, b]
                    ),
                )

    def _send_support(self, idx: list, c: dict[str, np.ndarray], rows: np.ndarray) -> None:
        """The stance feet as a closed ground polygon at ``rows`` (none without feet)."""
        strips, lengths = [], []
        for r in rows:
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

    def close(self) -> None:
        self.rec.flush()
        self.rec.disconnect()


def serve(
    conn,
    targets,
    cfg,
    sc: SceneDescription,
    extra_groups,
    layout: Layout,
    width: int,
    robot: str | None = None,
) -> None:
    """The sender process: ("rows", n, events) headers, each followed by its n rows as raw
    bytes (:mod:`app.sinks.column_buffer`'s ``layout``, ``width`` values a row), then ("close",).
    The robot model (``robot``'s URDF meshes where they load, else primitives) is logged
    once, after the loop has been told the sender is ready (building the meshes the first
    time takes seconds; rows wait in the pipe meanwhile)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_IGN)  # closed by the parent, or at the pipe's end
    leave_the_loop_alone()
    try:
        sender = RerunSender(targets, cfg, sc, extra_groups)
    except Exception as exc:
        conn.send(("error", f"{type(exc).__name__}: {exc}"))
        return
    conn.send(("ready", sender.lines))
    try:
        scene.log_robot_model(sender.rec, sc, robot)
        while True:
            try:
                msg = conn.recv()
            except (EOFError, OSError):
                break
            if msg[0] == "rows":
                try:
                    data = conn.recv_bytes()
                except (EOFError, OSError):
                    break
                sender.send(unpack(data, layout, width), msg[1], msg[2])
            else:
                break
    finally:
        sender.close()
        with contextlib.suppress(BrokenPipeError, OSError):
            conn.send(("closed", None))
