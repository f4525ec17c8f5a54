"""``lta-console record``: teleoperated episodes into a LeRobot v3.0 dataset, headless.

Each episode starts the robot afresh at home (a new simulation and controller), runs the
one control loop (``app.loop``) on the simulation clock for ``episode_time_s`` with the
dataset sink beside it (and Rerun's, with ``--rerun``), and is committed before the next
starts (``writer``). A replayed clip plays on across episodes (episode ``e`` starts at
``e · episode_time_s`` of clip time, looping), so ``--resume`` continues where the last
committed episode ended; its span of the clip is kept as ``mocap/episode-N.bvh``.
"""

from __future__ import annotations

import sys
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from app.backends.mujoco_sim import MujocoSim
from app.calibration import apply_thresholds
from app.dataset.frame_sink import DatasetSink
from app.dataset.layout import DatasetError
from app.dataset.mocap_segment import BvhText
from app.dataset.writer import DatasetWriter
from app.loop.clocks import SimClock
from app.loop.runner import ControlLoop
from app.serve_input import InputError, ServeInput
from lta_control.teleop.config import TeleopConfig
from lta_control.teleop.controller import TeleopController
from robots import registry

CAMERAS = ("front", "wrist")


@dataclass
class RecordConfig:
    """``lta-console record`` options. mocap: ``replay:FILE.bvh`` or ``virtual``.
    episode_time_s: simulated seconds per episode. fps: recording rate (integer).
    width, height: camera images, px (even: H.264 in yuv420p). rerun: telemetry targets.
    calibration: the operator's digit references and hysteresis (None: the defaults)."""

    mocap: str
    task: str
    episodes: int
    episode_time_s: float
    root: Path
    robot: str = registry.DEFAULT
    fps: int = 30
    resume: bool = False
    cameras: tuple[str, ...] = CAMERAS
    width: int = 256
    height: int = 192
    rerun: tuple = ()
    calibration: Path | None = None  # an operator calibration TOML (lta-console calibrate)


def check(cfg: RecordConfig) -> None:
    if cfg.episodes < 1:
        raise DatasetError(f"--episodes must be >= 1, got {cfg.episodes}")
    if cfg.episode_time_s <= 0:
        raise DatasetError(f"--episode-time-s must be > 0, got {cfg.episode_time_s}")
    if not 1 <= cfg.fps <= 500:
        raise DatasetError(f"--fps must be 1..500 (the loop runs at 500 Hz), got {cfg.fps}")
    if cfg.width % 2 or cfg.height % 2:
        raise DatasetError(f"camera size {cfg.width}x{cfg.height} must be even (H.264, yuv420p)")
    if not cfg.task.strip():
        raise DatasetError("--task must name the task")


def run_record(cfg: RecordConfig, say: Callable[[str], None] = print) -> dict:
    """Record ``cfg.episodes`` episodes; returns a summary (episodes written, removed)."""
    check(cfg)
    desc = registry.get(cfg.robot)
    try:
        inp = ServeInput.open(cfg.mocap, calibration=cfg.calibration)
    except InputError as exc:
        raise DatasetError(str(exc)) from exc
    if inp.live is not None:
        inp.close()
        raise DatasetError("record: --mocap axis: is not supported headless here; use replay:FILE or virtual")
    bvh = BvhText(inp.clip_path) if inp.clip_path is not None else None
    spec = MujocoSim.camera_spec_of(desc, cfg.cameras, cfg.width, cfg.height)
    joints = [j.name for j in desc.joints]
    writer = DatasetWriter(
        cfg.root, desc.name, cfg.fps, joints, cfg.cameras, cfg.width, cfg.height, cfg.resume, camera_spec=spec
    )
    for path in writer.removed:
        say(f"record: removed a partial episode's file {path}")
    done = []
    telemetry = None
    try:
        if cfg.rerun:  # one recording for all episodes, one after another on its timelines
            from app.sinks.rerun_sink import RerunSink

            telemetry = RerunSink(cfg.rerun, _home_sim(desc), TeleopConfig().dt)
        for k in range(cfg.episodes):
            done.append(_episode(cfg, desc, inp, bvh, writer, telemetry, k))
            say(f"record: episode {done[-1]['episode']} saved ({done[-1]['frames']} frames)")
    finally:
        if telemetry is not None:
            telemetry.close()
        writer.close()
        inp.close()
    return {"root": str(cfg.root), "episodes": done, "removed": writer.removed, "total": writer.episodes}


def _episode(
    cfg: RecordConfig, desc, inp: ServeInput, bvh: BvhText | None, writer: DatasetWriter, telemetry, k: int
) -> dict:
    """Record and commit one episode (the ``k``-th of this run), with ``telemetry`` beside
    it (a Rerun sink, or None)."""
    tcfg = TeleopConfig()
    dt = tcfg.dt
    ctl = TeleopController(desc, tcfg)
    if inp.calibration is not None:
        apply_thresholds(inp.calibration, ctl.selector.left, ctl.selector.right, inp.mirror)
    q0 = ctl.frames.home_q()
    sim = MujocoSim(desc, np.concatenate([q0[:7], ctl.frames.joints_of(q0)]))
    frames = max(1, round(cfg.episode_time_s * cfg.fps))
    ep = writer.begin_episode(cfg.task, frames)
    t0 = 0.0
    if inp.replay is not None:
        t0 = (ep.index * cfg.episode_time_s) % inp.replay.duration
        inp.replay_t = t0
    sink = DatasetSink(writer, ep, sim, dt, desc.ee_frame, cfg.cameras, cfg.width, cfg.height)
    try:
        sink.capture(sim.read())
    except Exception as exc:  # no OpenGL context: the usual cause is a machine without a display
        writer.discard_episode(ep)
        raise DatasetError(
            f"cannot render the cameras ({type(exc).__name__}: {exc}); without a display, set MUJOCO_GL=egl"
        ) from exc
    sinks: list = [sink]
    # One tick more than the last frame's time: its action comes from the tick after it.
    n_ticks = int(np.ceil((frames - 1) / cfg.fps / dt)) + 2
    if telemetry is not None:
        telemetry.rebind(sim, k * n_ticks, k * n_ticks * dt)
        sinks.append(telemetry)
    try:
        ControlLoop(sim, ctl, lambda t: inp.frame(t, dt), SimClock(dt, n_ticks), sinks).run()
    except BaseException:
        writer.discard_episode(ep)
        raise
    if ep.n < frames:
        writer.discard_episode(ep)
        raise DatasetError(f"episode {ep.index}: {ep.n} of {frames} frames recorded")
    if bvh is not None:
        ep.mocap = bvh.segment(t0, t0 + cfg.episode_time_s)
    return writer.end_episode(ep)


def _home_sim(desc) -> MujocoSim:
    frames = TeleopController(desc).frames
    q0 = frames.home_q()
    return MujocoSim(desc, np.concatenate([q0[:7], frames.joints_of(q0)]))


def main_record(cfg: RecordConfig) -> int:
    try:
        summary = run_record(cfg, say=lambda s: print(s, flush=True))
    except DatasetError as exc:
        print(f"lta-console record: {exc}", file=sys.stderr)
        return 2
    print(f"record: {summary['total']} episodes in {summary['root']}", flush=True)
    return 0
