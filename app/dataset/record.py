"""``lta-console record``: teleoperated episodes into a LeRobot v3.0 dataset, headless.

Each episode starts the robot afresh at home (a new simulation and controller), runs the
one control loop (``app.loop``) for ``episode_time_s`` with the dataset sink beside it (and
Rerun's, with ``--rerun``), and is committed before the next starts (``writer``).

- A replayed clip runs on the simulation clock, as fast as the simulation goes, and plays on
  across episodes (episode ``e`` starts at ``e · episode_time_s`` of clip time, looping), so
  ``--resume`` continues where the last committed episode ended; its span of the clip is
  kept as ``mocap/episode-N.bvh``.
- A live suit (``axis:HOST:PORT``, ``axis-udp:``) runs in real time (``PacedClock``), after
  the stream's first frame has arrived; the rows the stream delivered during the episode are
  kept as its BVH (``episode_mocap.LiveTrack``). A progress bar shows the episode's time.
"""

from __future__ import annotations

import sys
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from app.backends.mujoco_sim import MujocoSim
from app.dataset.episode_mocap import LiveTrack
from app.dataset.frame_sink import DatasetSink
from app.dataset.layout import DatasetError, check_fps
from app.dataset.mocap_segment import BvhText
from app.dataset.writer import DatasetWriter
from app.loop.clocks import PacedClock, SimClock
from app.loop.heap import heap_for
from app.loop.runner import ControlLoop
from app.operator.calibration import apply_thresholds
from app.operator.inputs import InputError, ServeInput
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
    #: Live input: how long to wait for the stream's first frame, s.
    connect_timeout_s: float = 30.0


def check(cfg: RecordConfig) -> None:
    if cfg.episodes < 1:
        raise DatasetError(f"--episodes must be >= 1, got {cfg.episodes}")
    if cfg.episode_time_s <= 0:
        raise DatasetError(f"--episode-time-s must be > 0, got {cfg.episode_time_s}")
    check_fps(cfg.fps, "--fps")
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
        _wait_for_stream(inp, cfg.connect_timeout_s)
        bvh = BvhText(Path(inp.live.template.path))
    else:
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
    live = None
    if inp.live is not None:  # real time; the stream's rows while it records are its BVH
        assert bvh is not None
        live = LiveTrack(bvh)
        inp.row_tap = live.add
        clock = PacedClock(dt, 0.00015, 0.94, spin=False, max_ticks=n_ticks)
        sinks.append(ProgressBar(f"episode {ep.index}", n_ticks, dt))
    else:
        clock = SimClock(dt, n_ticks)
    try:
        with heap_for(clock):  # live: no full collections mid-run
            ControlLoop(sim, ctl, lambda t: inp.frame(t, dt), clock, sinks).run()
    except BaseException:
        writer.discard_episode(ep)
        raise
    finally:
        inp.row_tap = None
    if ep.n < frames:
        writer.discard_episode(ep)
        raise DatasetError(f"episode {ep.index}: {ep.n} of {frames} frames recorded")
    if live is not None:
        ep.mocap = live.bvh()
    elif bvh is not None:
        ep.mocap = bvh.segment(t0, t0 + cfg.episode_time_s)
    return writer.end_episode(ep)


def _wait_for_stream(inp: ServeInput, timeout_s: float) -> None:
    """Block until the live stream has delivered a frame (else DatasetError naming it)."""
    import time

    assert inp.live is not None
    deadline = time.monotonic() + timeout_s
    while inp.live.newest() is None:
        if time.monotonic() > deadline:
            st = inp.live.status()
            inp.close()
            raise DatasetError(
                f"record: no frame from the live stream {st.address} within {timeout_s:.0f} s"
                + (f" ({st.last_error})" if st.last_error else "")
            )
        time.sleep(0.05)


class ProgressBar:
    """A loop sink that draws ``[#####.....] 3.2 / 10.0 s`` on stderr about twice a second
    (one line per episode when stderr is not a terminal)."""

    def __init__(self, label: str, ticks: int, dt: float, width: int = 30) -> None:
        self.label, self.ticks, self.dt, self.width = label, ticks, dt, width
        self.every = max(1, round(0.5 / dt))
        self.tty = sys.stderr.isatty()

    def on_tick(self, rec) -> bool:
        done = rec.i + 1
        if done % self.every and done != self.ticks:
            return False
        if self.tty or done == self.ticks:
            k = round(self.width * done / self.ticks)
            bar = "#" * k + "." * (self.width - k)
            end = "\n" if done == self.ticks else ""
            print(f"\r{self.label} [{bar}] {done * self.dt:.1f} / {self.ticks * self.dt:.1f} s", end=end,
                  file=sys.stderr, flush=True)  # fmt: skip
        return False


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
