"""The long-running control service behind ``lta-console serve``.

One thread runs the fixed-rate loop: controller at 500 Hz, MuJoCo PD at 1 kHz, in
wall-clock time. Everything else (the browser console, the status endpoint) talks
to it in two ways only: commands go into a queue the loop drains at the start of a
tick, and the loop publishes an immutable :class:`Snapshot` every ``publish_every``
ticks that readers take without blocking it.
"""

from __future__ import annotations

import queue
import threading
import time
from collections.abc import Callable
from dataclasses import asdict

import numpy as np

from app.backends.base import SimulatedBackend
from app.backends.registry import UnknownBackendError, open_backend
from app.learning.ts4_policy import load_ts4_policy
from app.loop.clocks import PacedClock
from app.loop.link_guard import LinkGuard, remote_time_scale
from app.loop.runner import ControlLoop, TickRecord
from app.operator.calibration import apply_thresholds
from app.operator.inputs import InputError, ServeInput
from app.serve.config import ServeConfig  # re-exported: callers import it from here
from app.serve.snapshot import Snapshot
from lta_control.errors import LtaError
from lta_control.teleop.controller import TeleopController
from lta_control.types import JointCommand, MeasuredState, OperatorFrame
from lta_control.wbc.support_polygon import signed_margin
from robots import registry
from robots.description import FOOT_ORDER

#: TeleopConfig fields the console may change while running.
TUNABLE = frozenset({"ee_gain", "base_gain", "w_ee", "w_base", "w_com", "w_joint"})


class ServiceError(LtaError):
    """Bad service configuration (unknown robot, undrivable clip, bad mocap spec)."""


class ControlService:
    """Owns the robot, controller, simulation and mocap source; runs the loop thread."""

    def __init__(self, cfg: ServeConfig) -> None:
        if cfg.robot not in registry.names():
            raise ServiceError(f"unknown robot {cfg.robot!r}; choose one of {registry.names()}")
        self.cfg = cfg
        self.desc = registry.get(cfg.robot)
        try:
            self.input = ServeInput.open(cfg.mocap, cfg.mocap_template, cfg.calibration)
            self.input.filter = cfg.mocap_filter.make()
        except InputError as exc:
            raise ServiceError(str(exc)) from exc
        try:
            self.ctl = TeleopController(
                self.desc, cfg.teleop, ts4_policy=load_ts4_policy(cfg.teleop, self.desc.name)
            )
        except LtaError as exc:
            raise ServiceError(str(exc)) from exc
        self._apply_calibration()
        q0 = self.ctl.frames.home_q()
        q0_pin = np.concatenate([q0[:7], self.ctl.frames.joints_of(q0)])
        try:
            self.backend = open_backend(cfg.backend, self.desc, q0_pin, cfg.link)
        except (UnknownBackendError, LtaError) as exc:
            raise ServiceError(str(exc)) from exc
        self.recorder = self._open_recorder()
        self._commands: queue.SimpleQueue = queue.SimpleQueue()
        self._last_frame: OperatorFrame | None = None
        self._thread: threading.Thread | None = None
        self._snapshot: Snapshot | None = None
        self.estop = False
        self.clock = PacedClock(
            cfg.teleop.dt,
            cfg.rest_s,
            cfg.max_cpu_share,
            spin=cfg.realtime,
            duration_s=cfg.duration_s,
            max_ticks=cfg.max_ticks,
            time_scale=remote_time_scale(self.backend),  # a robot-sim slower than real time
        )
        self.clock.on_window.append(self._refresh_timing)
        self._hold: JointCommand | None = None
        self._rate_t0 = 0.0
        self._rate_n = 0
        self._published_tick = 0
        self.loop_hz = 0.0
        self.error: str | None = None  # last loop exception (the loop holds the robot)
        self.guard: LinkGuard | None = None  # the link watchdog of a remote robot
        self._timing: dict = {}
        self.on_publish: Callable[[Snapshot], None] | None = None  # called in the loop thread
        #: More sinks for the loop (set before start: a dataset sink, benchmarks).
        self.extra_sinks: list = []
        self._publish(self.backend.read())

    # -- commands (any thread) ----------------------------------------------------------
    def submit(self, kind: str, value: object = None) -> None:
        """Queue a command for the loop: ``codes`` ((left, right) strings), ``hand``
        ((position (3,), rotation (3, 3)) hip frame), ``estop`` (bool), ``home``,
        ``pause`` (bool), ``seek`` (s), ``speed`` (x), ``mu`` (float)."""
        self._commands.put((kind, value))

    @property
    def ticks(self) -> int:
        return self.clock.ticks

    @property
    def deadline_misses(self) -> int:
        """Periods whose tick ended late or never ran (skipped)."""
        return self.clock.deadline_misses

    @property
    def skipped_periods(self) -> int:
        return self.clock.skipped_periods

    def timing(self) -> dict:
        """The loop's timing figures (:meth:`app.loop.clocks.PacedClock.timing`)."""
        return self.clock.timing()

    def _refresh_timing(self) -> None:
        self._timing = self.clock.timing()

    def snapshot(self) -> Snapshot:
        snap = self._snapshot
        assert snap is not None
        return snap

    # -- lifecycle ----------------------------------------------------------------------
    def start(self) -> None:
        self._thread = threading.Thread(target=self._run, name="control-loop", daemon=True)
        self._thread.start()

    def run_here(self) -> None:
        """Run the loop in the calling thread until :meth:`stop` (or ``duration_s``)."""
        self._run()

    def stop(self, timeout: float = 2.0) -> None:
        self.clock.stop()
        if self._thread is not None:
            self._thread.join(timeout)
        self.input.close(timeout=max(timeout, 0.5))

    @property
    def running(self) -> bool:
        return self._thread is not None and self._thread.is_alive()

    # -- the loop -----------------------------------------------------------------------
    def _apply_commands(self) -> None:
        while True:
            try:
                kind, value = self._commands.get_nowait()
            except queue.Empty:
                return
            if kind == "estop":
                self.estop = bool(value)
                if self.estop:
                    self.ctl.emergency_hold()
                    self._hold = None
            elif kind == "tune":
                name, v = value  # type: ignore[misc]
                self._tune(str(name), float(v))
            elif kind == "record":
                if self.recorder is None:
                    self.error = "record: start serve with --dataset DIR to record episodes"
                else:
                    self.recorder.command(value)
            elif kind == "mu":
                # Takes effect on the next strategy entry (eq 3.14 anchors with μ).
                self.ctl.config.mu_position = float(value)  # type: ignore[arg-type]
            else:
                self.input.command(kind, value)
                if kind == "mirror":
                    self._apply_calibration()

    def _hands(self) -> dict:
        """Per hand the live flexion (0 open .. 1 closed) and the decoder's thresholds, the
        active calibration and the prompt of one in progress: the console's flexion bars."""
        inp, sel, f = self.input, self.ctl.selector, self._last_frame
        refs = None
        if inp.live is not None:
            refs = inp.live.converter.references
        elif inp.replay is not None:
            refs = inp.replay.references
        ref = None if refs is None else next((r for r in refs.values() if r is not None), None)
        out: dict = {
            "calibration": inp.calibration.label if inp.calibration is not None else None,
            "references": None if ref is None else ref.source,
            "prompt": inp.prompt,
        }
        for side, dec in (("left", sel.left), ("right", sel.right)):
            flex = None if f is None else getattr(f, f"{side}_flexion")
            out[side] = {
                "flexion": None if flex is None else [round(float(x), 3) for x in flex],
                "close_above": list(dec.close_above),
                "open_below": list(dec.open_below),
            }
        return out

    def _apply_calibration(self) -> None:
        """The operator calibration's hysteresis on the controller's digit decoders."""
        cal = self.input.calibration
        if cal is not None:
            apply_thresholds(cal, self.ctl.selector.left, self.ctl.selector.right, self.input.mirror)

    def _tune(self, name: str, value: float) -> None:
        """Set a TeleopConfig weight/gain; gains also retune the running task at once,
        weights take effect at the next strategy entry (tasks are built there)."""
        if name not in TUNABLE:
            self.error = f"tune: {name!r} is not tunable ({sorted(TUNABLE)})"
            return
        setattr(self.ctl.config, name, value)
        frame = {"ee_gain": self.ctl.desc.ee_frame, "base_gain": self.ctl.desc.base_frame}.get(name)
        if frame is not None:
            self.ctl.problem.retune(frame, value)

    def _hold_command(self, state: MeasuredState) -> JointCommand:
        """E-stop: PD on the measured joints with zero velocity (damped hold)."""
        if self._hold is None:
            f = self.ctl.frames
            q = state.q.copy()
            n = q.size
            self._hold = JointCommand(q=q, dq=np.zeros(n), tau_ff=np.zeros(n), kp=f.kp.copy(), kd=f.kd.copy())
            # keep gravity compensation so the hold does not sag
            stance = [f.feet[k] for k in self.ctl.stance]
            self.ctl.kin.update(self.ctl.q)
            tau = self.ctl.feedforward.torques(self.ctl.q, stance)
            self._hold.tau_ff[:] = tau[f.iv - 6]
        return self._hold

    # -- the loop's parts: source, controller, sink -----------------------------------------
    def _source(self, t: float) -> OperatorFrame | None:
        """Drain the console's commands, then the operator frame for this tick (none while
        the e-stop holds: the replay clock stands still)."""
        self._apply_commands()
        frame = None if self.estop else self.input.frame(t, self.clock.period_s)
        if self.input.calibration_changed:  # the console's Calibrate finished
            self.input.calibration_changed = False
            self._apply_calibration()
        if frame is not None:
            self._last_frame = frame
        return frame

    def step(self, t: float, state: MeasuredState, frame: OperatorFrame | None) -> JointCommand:
        """The service's controller: the teleop controller, or the damped hold while the
        e-stop is latched. A controller exception latches the e-stop and holds."""
        if self.estop:
            return self._hold_command(state)
        try:
            return self.ctl.step(t, state, frame)
        except Exception as exc:
            self.error = f"{type(exc).__name__}: {exc}"
            self.estop = True
            self.ctl.emergency_hold()
            self._hold = None
            return self._hold_command(state)

    @property
    def last_tick(self):
        """The teleop controller's record of this tick (the loop's ``TickRecord.info``, read
        by the sinks); None while the e-stop holds (the controller did not run)."""
        return None if self.estop else self.ctl.last_tick

    def on_tick(self, rec: TickRecord) -> bool:
        """Snapshot sink: a snapshot (~0.2 ms with its pickling) waits for a tick that left
        at least half the period free, or four publish periods at most."""
        since = self.clock.ticks - self._published_tick
        if since >= self.cfg.publish_every and (
            self.clock.slack_s() > 0.5 * self.clock.period_s or since >= 4 * self.cfg.publish_every
        ):
            self._publish(rec.after)
            self._published_tick = self.clock.ticks
        return False

    def _open_recorder(self):
        """The console's dataset recorder for ``cfg.dataset`` (None without one)."""
        if self.cfg.dataset is None:
            return None
        if not isinstance(self.backend, SimulatedBackend):
            raise ServiceError(
                f"--dataset: recording needs a simulated backend (cameras), not {self.cfg.backend!r}"
            )
        from app.dataset.console_recorder import open_recorder
        from app.dataset.layout import DatasetError

        try:
            return open_recorder(self.cfg, self.backend, self.desc, self.input, print)
        except (DatasetError, TypeError, ValueError) as exc:
            raise ServiceError(f"--dataset: {exc}") from exc

    def _open_telemetry(self):
        """The Rerun sink for ``cfg.rerun`` (None without targets)."""
        if not self.cfg.rerun:
            return None
        from app.sinks.rerun_sink import RerunSink
        from app.sinks.rerun_target import RerunTargetError, parse_targets

        try:
            targets = parse_targets(self.cfg.rerun)
        except RerunTargetError as exc:
            raise ServiceError(str(exc)) from exc
        sink = RerunSink(targets, self.backend, self.clock.period_s)
        for line in sink.lines:
            print(line, flush=True)
        return sink

    def emergency_hold(self) -> None:
        """TS0 at once (the link guard's hold on a stale remote robot)."""
        self.ctl.emergency_hold()

    def _run(self) -> None:
        self._published_tick = 0
        controller = self
        if not isinstance(self.backend, SimulatedBackend):  # a remote robot: hold on a stale link
            controller = self.guard = LinkGuard(self, self.backend, self.cfg.link.stale_s)  # type: ignore[arg-type,assignment]
        telemetry = self._open_telemetry()
        rec = () if self.recorder is None else (self.recorder,)
        sinks = (self, *self.extra_sinks, *rec, *(() if telemetry is None else (telemetry,)))
        loop = ControlLoop(self.backend, controller, self._source, self.clock, sinks)
        try:
            loop.run()
            self._publish(self.backend.read())
        finally:
            if telemetry is not None:
                telemetry.close()
            if self.recorder is not None:
                self.recorder.close()
            self.backend.close()

    def _publish(self, m_state: MeasuredState) -> None:
        """A snapshot of the controller and of the measured state ``m_state``."""
        ctl = self.ctl
        now = time.perf_counter()
        self._rate_n += 1
        if now - self._rate_t0 >= 1.0:
            self.loop_hz = self._rate_n * self.cfg.publish_every / (now - self._rate_t0)
            self._rate_t0, self._rate_n = now, 0
        # Measured frames from the controller's last tick record; the strategy, codes and
        # targets are read live (an e-stop switches to TS0 between ticks).
        tick = ctl.last_tick
        feet = dict(tick.feet_measured) if tick is not None and tick.feet_measured is not None else {}
        com = tick.com_measured if tick is not None and tick.com_measured is not None else ctl.kin.com
        ee = tick.ee_measured if tick is not None and tick.ee_measured is not None else np.zeros(3)
        margin = None
        if len(ctl.stance) >= 3 and feet:
            margin = signed_margin(com[:2], np.array([feet[k][:2] for k in ctl.stance])) * 1e3
        target = ctl.ee_target
        ee_err = None
        if target is not None and ctl.strategy_name.startswith("TS1"):
            ee_err = float(np.linalg.norm(target[0] - ee)) * 1e3
        # CoP on flat ground: the foot positions weighted by their normal forces.
        forces = m_state.foot_force
        assert forces is not None  # the simulated backend always reports foot forces
        cop = None
        if feet and forces.sum() > 1.0:
            cop = sum(forces[i] * np.asarray(feet[k])[:2] for i, k in enumerate(FOOT_ORDER)) / forces.sum()
        sel = ctl.selector
        poses = self.backend.body_poses()
        bq = m_state.base_quat  # x y z w
        inp = self.input
        live = inp.live.status() if inp.live is not None else None
        self._snapshot = Snapshot(
            t=ctl.t,
            strategy=ctl.strategy_name,
            phase=str(getattr(ctl.strategy, "phase", "")),
            waiting=ctl.strategy.waiting,
            gave_up=ctl.strategy.gave_up,
            left_code=getattr(sel, "left_code", None),
            right_code=getattr(sel, "right_code", None),
            estop=self.estop,
            paused=inp.paused,
            ee=ee,
            ee_target=None if target is None else np.array(target[0]),
            base_pos=m_state.base_pos.copy(),
            base_quat_wxyz=np.array([bq[3], bq[0], bq[1], bq[2]]),
            feet={k: np.asarray(v).copy() for k, v in feet.items()},
            stance=tuple(ctl.stance),
            contacts=tuple(bool(c) for c in m_state.foot_contact) if self.ticks else (True,) * 4,
            com=np.asarray(com).copy(),
            com_margin_mm=margin,
            cop=cop,
            body_pos=poses.pos,
            body_quat_wxyz=poses.quat_wxyz,
            tick_us=ctl.tick_us,
            qp_us=ctl.qp_solve_us,
            loop_hz=self.loop_hz,
            ticks=self.ticks,
            deadline_misses=self.deadline_misses,
            qp_failures=ctl.qp_failures,
            last_error=(self.guard.alarms.alarm if self.guard is not None else None)
            or self.error
            or inp.error
            or ctl.last_error,
            mocap_age_s=inp.age_s(live),
            ee_error_mm=ee_err,
            replay_t=inp.replay_t if inp.replay is not None else None,
            replay_name=inp.clip_path.name if inp.clip_path is not None else None,
            hand=inp.hands.right.position.copy() if inp.source == "virtual" else None,
            timing=self._timing,
            mocap_source=inp.source,
            live=None if live is None else asdict(live),
            loop_replay=inp.loop_replay,
            hands=self._hands(),
            recording=None if self.recorder is None else self.recorder.status(),
        )
        if self.on_publish is not None:
            self.on_publish(self._snapshot)


__all__ = ["ControlService", "ServeConfig", "ServiceError", "Snapshot"]
