"""The one control loop: its order of calls, its clocks and its sinks' power to stop it.

The backends here are recording doubles (the loop's contract is the order in which it
calls them, whatever the robot); the real MuJoCo backend is tested in test_mujoco_backend.py.
"""

from __future__ import annotations

import os
import signal
import threading

import numpy as np
import pytest

from app.backends.base import BackendMode, BodyPoses, SceneDescription
from app.loop.clocks import PacedClock, SimClock
from app.loop.runner import ControlLoop, TickRecord
from lta_control.types import JointCommand, MeasuredState

N = 2


def _state(t: float) -> MeasuredState:
    z = np.zeros(3)
    return MeasuredState(t, z, np.array([0, 0, 0, 1.0]), z, z, np.zeros(N), np.zeros(N), np.ones(4, bool))


class RealRobot:
    """A Backend with no advance(): time passes by itself."""

    def __init__(self) -> None:
        self.calls: list[str] = []
        self.t = 0.0

    joint_names = ("a", "b")
    mode = BackendMode.RUN

    def connect(self) -> None: ...

    def close(self) -> None: ...

    def __enter__(self):
        return self

    def __exit__(self, *exc: object) -> None: ...

    def read(self) -> MeasuredState:
        self.calls.append("read")
        return _state(self.t)

    def send(self, cmd: JointCommand) -> JointCommand:
        self.calls.append("send")
        return JointCommand(np.clip(cmd.q, -1.0, 1.0), cmd.dq, cmd.tau_ff, cmd.kp, cmd.kd)

    def scene(self) -> SceneDescription:
        return SceneDescription((), ())

    def body_poses(self) -> BodyPoses:
        return BodyPoses(np.zeros((0, 3)), np.zeros((0, 4)))


class SimRobot(RealRobot):
    """A SimulatedBackend: the loop advances its time."""

    def advance(self, dt: float) -> None:
        self.calls.append("advance")
        self.t += dt

    @property
    def time(self) -> float:
        return self.t

    def render(self, camera: str, width: int, height: int) -> np.ndarray:
        return np.zeros((height, width, 3), np.uint8)


class Echo:
    """Commands q = the source's number; keeps a record of each tick."""

    def __init__(self) -> None:
        self.seen: list[tuple[float, float, float]] = []

    def step(self, t: float, state: MeasuredState, command: float) -> JointCommand:
        self.seen.append((t, state.t, command))
        self.last_tick = ("tick", t)
        z = np.zeros(N)
        return JointCommand(np.full(N, command), z, z, z, z)


class Keep:
    def __init__(self, stop_at: int | None = None) -> None:
        self.recs: list[TickRecord] = []
        self.stop_at = stop_at

    def on_tick(self, rec: TickRecord) -> bool:
        self.recs.append(rec)
        return rec.i == self.stop_at


def test_a_simulated_backend_is_read_once_per_tick_after_it_advanced():
    robot, ctl, sink = SimRobot(), Echo(), Keep()
    ControlLoop(robot, ctl, lambda t: 2.0, SimClock(0.002, 3), [sink]).run()
    assert robot.calls == ["read"] + ["send", "advance", "read"] * 3
    # each tick's state is the previous tick's after; the command went through the backend's clip
    assert [r.state.t for r in sink.recs] == [0.0, 0.002, 0.004]
    assert [round(r.after.t, 6) for r in sink.recs] == [0.002, 0.004, 0.006]
    assert all(np.all(r.sent.q == 1.0) and r.command == 2.0 for r in sink.recs)
    assert [r.info for r in sink.recs] == [("tick", 0.0), ("tick", 0.002), ("tick", 0.004)]


def test_a_real_robot_is_read_at_the_start_of_each_tick_and_after_the_send():
    robot = RealRobot()
    ControlLoop(robot, Echo(), lambda t: 0.5, SimClock(0.002, 2), [Keep()]).run()
    assert robot.calls == ["read"] + ["read", "send", "read"] * 2


def test_a_sink_ends_the_run_and_the_others_still_see_that_tick():
    first, second = Keep(stop_at=4), Keep()
    loop = ControlLoop(SimRobot(), Echo(), lambda t: 0.0, SimClock(0.002, 100), [first, second])
    loop.run()
    assert loop.ticks == 5 and len(first.recs) == len(second.recs) == 5


def test_the_paced_clock_counts_ticks_and_stops_after_max_ticks():
    clock = PacedClock(0.002, rest_s=0.0, max_cpu_share=0.94, spin=False, max_ticks=7)
    robot, ctl = SimRobot(), Echo()
    ControlLoop(robot, ctl, lambda t: 0.0, clock, []).run()
    assert clock.ticks == 7 and len(ctl.seen) == 7
    # the paced clock's time is the sum of its periods
    assert np.allclose([s[0] for s in ctl.seen], np.arange(7) * 0.002)
    # stopped after the 7th: the robot was commanded 7 times, and the clock stays stopped
    assert robot.calls == ["read"] + ["send", "advance", "read"] * 7
    assert clock.begin_tick() is False and clock.ticks == 7


class SignalsItself:
    """A sink that receives SIGTERM while it holds a lock, as a telemetry sink's row
    writer does; the rest of its tick must still run."""

    def __init__(self, at: int, times: int = 1) -> None:
        self.at, self.times = at, times
        self.lock = threading.Lock()
        self.finished: list[int] = []

    def on_tick(self, rec: TickRecord) -> bool:
        with self.lock:
            if rec.i == self.at:
                for _ in range(self.times):
                    os.kill(os.getpid(), signal.SIGTERM)  # the handler runs right after this call
            self.finished.append(rec.i)
        return False


class TerminatedError(Exception):
    pass


def _raise_terminated(signum: int, frame: object) -> None:
    raise TerminatedError(signum)


@pytest.fixture
def sigterm_raises():
    prev = signal.signal(signal.SIGTERM, _raise_terminated)
    yield
    signal.signal(signal.SIGTERM, prev)


def test_a_signal_takes_effect_after_the_tick_with_every_sink_done(sigterm_raises):
    sink, after = SignalsItself(at=3), Keep()
    loop = ControlLoop(SimRobot(), Echo(), lambda t: 0.0, SimClock(0.002, 100), [sink, after])
    with pytest.raises(TerminatedError):
        loop.run()
    # the sink finished the tick it was signalled in, released its lock, and the next
    # sink saw that tick; no further tick ran
    assert sink.finished == [0, 1, 2, 3] and not sink.lock.locked()
    assert len(after.recs) == 4 and loop.ticks == 4
    assert signal.getsignal(signal.SIGTERM) is _raise_terminated  # the handler is back


def test_a_signal_in_the_last_tick_still_ends_the_run(sigterm_raises):
    sink = SignalsItself(at=4)
    with pytest.raises(TerminatedError):
        ControlLoop(SimRobot(), Echo(), lambda t: 0.0, SimClock(0.002, 5), [sink]).run()
    assert sink.finished == [0, 1, 2, 3, 4]


def test_a_second_signal_is_not_held_back(sigterm_raises):
    """Asked twice, the loop does not wait for the tick (it may be the tick that hangs)."""
    sink = SignalsItself(at=2, times=2)
    with pytest.raises(TerminatedError):
        ControlLoop(SimRobot(), Echo(), lambda t: 0.0, SimClock(0.002, 100), [sink]).run()
    assert sink.finished == [0, 1]


def test_a_loop_outside_the_main_thread_leaves_signals_alone(sigterm_raises):
    seen: list[object] = []

    def run() -> None:
        class Look:
            def on_tick(self, rec: TickRecord) -> bool:
                seen.append(signal.getsignal(signal.SIGTERM))
                return False

        ControlLoop(SimRobot(), Echo(), lambda t: 0.0, SimClock(0.002, 2), [Look()]).run()

    th = threading.Thread(target=run)
    th.start()
    th.join()
    assert seen == [_raise_terminated] * 2
