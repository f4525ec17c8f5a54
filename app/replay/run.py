"""Headless replay: a recorded mocap clip drives the controller and the MuJoCo robot.

Fixed-rate loop in simulated time: every controller period (2 ms) the mocap
source is sampled at ``t · speed``, the controller computes a command, and the
simulation runs its 1 kHz PD for one period. Not paced to the wall clock (the
report gives the real-time factor); the operator console paces the same loop.

On a remote robot (``--backend zenoh``) the robot runs in real time by itself, so the
loop is paced to the wall clock (``PacedClock``, sleeping through the slack) and its
controller is wrapped in the console-side link watchdog (``app.loop.link_guard``); the report
then also has ``backend``, ``link`` (round trips, rejected messages, alarms) and
``paced`` (deadline misses of the wall-clock loop).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from app.backends.base import Backend
from app.backends.options import BackendOptions
from app.backends.registry import open_backend
from app.learning.ts4_policy import load_ts4_policy
from app.loop.clocks import PacedClock
from app.loop.heap import heap_for
from app.loop.link_guard import clock_and_controller, remote_report
from app.loop.runner import ControlLoop, TickRecord
from app.operator.calibration import CalibrationError, apply_thresholds, check_skeleton, load_calibration
from app.replay.metrics import TickInfo
from app.replay.metrics_worker import InlineMetrics, MetricsProcess, MetricsSetup
from app.replay.strategy_outcomes import give_up_summary, latency_summary
from app.sinks.rerun_target import RerunTarget
from lta_control.errors import LtaError
from lta_control.teleop.config import TeleopConfig
from lta_control.teleop.controller import TeleopController
from lta_control.teleop.direct_controller import DirectController
from lta_control.teleop.tick_record import TeleopTick
from lta_control.types import OperatorFrame
from mocap_adapters.bvh import load_bvh
from mocap_adapters.bvh_source import BvhReplaySource
from mocap_adapters.skeleton import check_drivable
from robots import registry

#: Ticks whose mocap frames are sampled in one vectorised call (0.5 s of clip at 500 Hz).
_BLOCK = 250


class ReplayError(LtaError):
    """The clip cannot drive the robot (message says why, naming the file)."""


@dataclass
class ReplayConfig:
    """``lta-console replay`` options.

    clip: BVH file. robot: registry name. speed: mocap time per simulated time.
    controller: "wbc" (thesis IK-WBC) or "direct" (EE-only baseline, Fig. 3.5).
    mirror: the left hand is the control hand. tail_s: simulated time after the
    clip ends (the robot holds in TS0). duration_s: stop early (None = clip + tail).
    metrics_process: compute the report metrics in a worker process beside the loop
    (see app.replay.metrics_worker); False computes them in this process.
    rerun: stream telemetry to these Rerun targets (closed on every exit path).
    calibration: an operator calibration TOML (``lta-console calibrate``): the digits'
    references and hysteresis; None: the skeleton's defaults.
    """

    clip: Path
    robot: str = registry.DEFAULT
    speed: float = 1.0
    controller: str = "wbc"
    mirror: bool = False
    trace: Path | None = None
    tail_s: float = 1.0
    duration_s: float | None = None
    teleop: TeleopConfig = field(default_factory=TeleopConfig)
    metrics_process: bool = True
    #: Rerun telemetry destinations (``--rerun``; app.sinks.rerun_target), none: off.
    rerun: tuple[RerunTarget, ...] = ()
    calibration: Path | None = None
    backend: str = "mujoco"  # app.backends.registry.BACKENDS
    link: BackendOptions = field(default_factory=BackendOptions)


def _strategies(transitions: list[tuple[str, float]], t_end: float) -> list[dict]:
    out = []
    for i, (name, t0) in enumerate(transitions):
        t1 = transitions[i + 1][1] if i + 1 < len(transitions) else t_end
        out.append({"name": name, "t_enter": round(t0, 4), "t_exit": round(t1, 4)})
    return out


def _count_dropouts(valid: list[bool], period_s: float, timeout_s: float) -> int:
    """Runs of invalid samples longer than the stream timeout."""
    drops, run = 0, 0
    limit = int(np.ceil(timeout_s / period_s))
    for v in valid:
        run = 0 if v else run + 1
        if run == limit:
            drops += 1
    return drops


class _BlockSource:
    """The clip's frame for each tick in turn, sampled ``_BLOCK`` ticks at a time (one
    vectorised call); None past the clip's end. Keeps each frame's validity."""

    def __init__(self, clip: BvhReplaySource, dt: float, speed: float, n_ticks: int) -> None:
        self.clip, self.dt, self.speed, self.n_ticks = clip, dt, speed, n_ticks
        self.i = 0
        self.block: list[OperatorFrame] = []
        self.valid: list[bool] = []

    def __call__(self, t: float) -> OperatorFrame | None:
        i = self.i
        self.i += 1
        if i % _BLOCK == 0:
            ticks = np.arange(i, min(i + _BLOCK, self.n_ticks)) * self.dt * self.speed
            self.block = self.clip.frames_at(ticks[ticks <= self.clip.duration])
        k = i % _BLOCK
        frame = self.block[k] if k < len(self.block) else None
        if frame is not None:
            self.valid.append(frame.valid)
        return frame


class _MetricsSink:
    """Feeds the report metrics the measured robot after each tick."""

    def __init__(self, metrics: InlineMetrics | MetricsProcess, ctl: TeleopController, dt: float) -> None:
        self.metrics, self.ctl, self.dt = metrics, ctl, dt

    def on_tick(self, rec: TickRecord) -> bool:
        a, tick = rec.after, rec.info
        assert isinstance(tick, TeleopTick)
        self.metrics.record(rec.t + self.dt, a.configuration(), a.dq, TickInfo.of(tick))
        return False


class _ObserverSink:
    def __init__(self, observer: Callable, ctl: TeleopController, sim: Backend, dt: float) -> None:
        self.observer, self.ctl, self.sim, self.dt = observer, ctl, sim, dt

    def on_tick(self, rec: TickRecord) -> bool:
        self.observer(rec.t + self.dt, self.ctl, self.sim)
        return False


def run_replay(
    cfg: ReplayConfig, observer: Callable[[float, TeleopController, Backend], None] | None = None
) -> dict:
    """Run the replay; returns the report dict. Raises ReplayError for undrivable clips.

    ``observer(t, controller, sim)`` is called after every tick (tests, debugging, viewers).
    """
    if cfg.controller not in ("wbc", "direct"):
        raise ReplayError(f"--controller must be 'wbc' or 'direct', got {cfg.controller!r}")
    if cfg.speed <= 0:
        raise ReplayError(f"--speed must be > 0, got {cfg.speed}")
    clip = load_bvh(cfg.clip)
    reason = check_drivable(clip, mirror=cfg.mirror)
    if reason is not None:
        raise ReplayError(reason)
    cal = None
    if cfg.calibration is not None:
        try:
            cal = load_calibration(cfg.calibration)
            check_skeleton(cal, clip, str(cfg.clip))
        except CalibrationError as exc:
            raise ReplayError(str(exc)) from exc
    clip_source = BvhReplaySource(clip, mirror=cfg.mirror, references=None if cal is None else cal.references)
    desc = registry.get(cfg.robot)
    try:
        ctl = (TeleopController if cfg.controller == "wbc" else DirectController)(
            desc, cfg.teleop, ts4_policy=load_ts4_policy(cfg.teleop, desc.name)
        )
    except LtaError as exc:
        raise ReplayError(f"teleop: {exc}") from exc
    if cal is not None:
        apply_thresholds(cal, ctl.selector.left, ctl.selector.right, cfg.mirror)
    q0 = ctl.frames.home_q()
    dt = cfg.teleop.dt
    clip_s = clip_source.duration / cfg.speed
    total = cfg.duration_s if cfg.duration_s is not None else clip_s + cfg.tail_s
    n_ticks = round(total / dt)
    setup = MetricsSetup(robot=desc.name, wbc=ctl.wbc, period_s=dt, trace=cfg.trace)
    metrics: InlineMetrics | MetricsProcess
    if cfg.metrics_process:
        metrics = MetricsProcess(setup, nq=7 + len(desc.joints), nj=len(desc.joints))
    else:
        metrics = InlineMetrics(setup)
    try:
        sim = open_backend(cfg.backend, desc, np.concatenate([q0[:7], ctl.frames.joints_of(q0)]), cfg.link)
    except BaseException:
        if isinstance(metrics, MetricsProcess):
            metrics.close()
        raise
    source = _BlockSource(clip_source, dt, cfg.speed, n_ticks)
    sinks: list = [_MetricsSink(metrics, ctl, dt)]
    if observer is not None:
        sinks.append(_ObserverSink(observer, ctl, sim, dt))
    telemetry = None
    if cfg.rerun:
        from app.sinks.rerun_sink import RerunSink

        telemetry = RerunSink(cfg.rerun, sim, dt)
        for line in telemetry.lines:
            print(line, flush=True)
        sinks.append(telemetry)
    clock, controller, guard = clock_and_controller(sim, ctl, dt, n_ticks, cfg.link.stale_s)
    remote = None
    try:
        # paced on a remote robot: no full collections mid-run (app.loop.heap)
        with heap_for(clock) as heap:
            ControlLoop(sim, controller, source, clock, sinks).run()
        if guard is not None:
            assert isinstance(clock, PacedClock)
            remote = remote_report(cfg.backend, sim, guard, clock, heap)
            sim.close()  # release control at once: the robot holds instead of tripping
        summary = metrics.finish()  # waits for the worker's last batch: inside the timed span
        wall = clock.stop_timer()
    except BaseException:
        if isinstance(metrics, MetricsProcess):
            metrics.close()
        raise
    finally:
        if telemetry is not None:
            telemetry.close()
        sim.close()
    valid = source.valid
    report = {
        "robot": desc.name,
        "clip": str(cfg.clip),
        "controller": cfg.controller,
        "speed": cfg.speed,
        "mirror": cfg.mirror,
        "sim_time_s": n_ticks * dt,
        **summary,
        "strategies": _strategies(ctl.transitions, n_ticks * dt),
        "auto_steps": ctl.auto_steps,
        "give_ups": give_up_summary(ctl.give_ups),
        "ts0_latency_s": latency_summary(ctl.ts0_latencies),
        "qp_failures": ctl.qp_failures,
        "last_qp_error": ctl.last_error,
        "realtime_factor": (n_ticks * dt) / wall if wall > 0 else None,
        "mocap": {
            "frames": clip_source.frames,
            "invalid_frames": int(np.count_nonzero(~clip_source.valid)),
            "dropouts": _count_dropouts(valid, dt, cfg.teleop.stream_timeout_s),
        },
    }
    if cal is not None:
        report["calibration"] = str(cfg.calibration)
    if remote is not None:
        report.update(remote)
    return report
