"""The console side's watchdog on a remote robot: hold when its state goes stale.

Zenoh's own lease (10 s) is far too slow for a robot. :class:`LinkGuard` wraps the
controller of a loop whose backend is remote (:class:`~app.backends.zenoh_backend.
ZenohBackend`): when the newest state is older than ``stale_s`` it raises an alarm,
switches the teleop controller to TS0 at once (``emergency_hold``: the IK freezes where
it is) and sends the last command again with zero velocity instead of stepping the
controller on stale data. When fresh state returns it steps the controller again; if
the robot's own watchdog put it in damping meanwhile, the guard re-engages it (MODE
run) once the link has been fresh for ``reengage_after_s``; the robot then blends from
where it is into the commands (no jump). An e-stop (damping for any other reason) is
never re-engaged here.
"""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass
from typing import Generic, Protocol, TypeVar

import numpy as np

from app.backends import wire
from app.backends.base import Backend, BackendMode, SimulatedBackend
from app.loop.clocks import PacedClock, SimClock
from app.loop.heap import HeapWatch
from lta_control.controller import Controller
from lta_control.types import JointCommand, MeasuredState

C = TypeVar("C")


class RemoteRobot(Protocol):
    """What the guard reads of a remote backend."""

    @property
    def mode(self) -> BackendMode: ...

    def state_age_s(self) -> float: ...

    @property
    def time_scale(self) -> float:
        """Robot seconds per wall second (INFO): the console's loop paces to it."""
        ...

    def trip_reason(self) -> wire.TripReason: ...

    def request_mode(self, mode: wire.WireMode) -> None: ...


@dataclass
class LinkAlarms:
    """What the guard saw: stale episodes, ticks held, the longest stale state, re-engages."""

    stale_events: int = 0
    held_ticks: int = 0
    longest_stale_ms: float = 0.0
    reengages: int = 0
    alarm: str | None = None  # the current alarm (None while the link is fresh)


class LinkGuard(Generic[C]):
    """A :class:`~lta_control.controller.Controller` that holds while the link is stale."""

    def __init__(
        self, inner: Controller[C], robot: RemoteRobot, stale_s: float, reengage_after_s: float = 0.2
    ) -> None:
        self.inner, self.robot = inner, robot
        self.stale_s, self.reengage_after_s = stale_s, reengage_after_s
        self.alarms = LinkAlarms()
        self._last: JointCommand | None = None
        self._hold: JointCommand | None = None
        self._fresh_since = time.monotonic()
        self._last_request = 0.0

    @property
    def last_tick(self) -> object | None:
        return getattr(self.inner, "last_tick", None)

    def step(self, t: float, state: MeasuredState, command: C) -> JointCommand:
        robot, a = self.robot, self.alarms
        age = robot.state_age_s()
        now = time.monotonic()
        if age > self.stale_s and self._last is not None:
            if a.alarm is None:
                a.stale_events += 1
                hold = getattr(self.inner, "emergency_hold", None)
                if hold is not None:
                    hold()
                last = self._last
                self._hold = JointCommand(last.q, np.zeros_like(last.dq), last.tau_ff, last.kp, last.kd)
            a.alarm = f"robot state {age * 1e3:.0f} ms old: holding (TS0)"
            a.held_ticks += 1
            a.longest_stale_ms = max(a.longest_stale_ms, age * 1e3)
            self._fresh_since = now
            assert self._hold is not None
            return self._hold
        a.alarm = None
        if (
            robot.mode is BackendMode.DAMPING
            and robot.trip_reason() is wire.TripReason.WATCHDOG
            and now - self._fresh_since >= self.reengage_after_s
            and now - self._last_request >= self.reengage_after_s
        ):
            robot.request_mode(wire.WireMode.RUN)
            self._last_request = now
            a.reengages += 1
        self._last = cmd = self.inner.step(t, state, command)
        return cmd


def remote_time_scale(backend: Backend) -> float:
    """A remote robot's time scale (robot seconds per wall second, from its INFO); 1 for a
    backend that does not say (a simulated one is a clock itself)."""
    return float(getattr(backend, "time_scale", 1.0))


def clock_and_controller(
    backend: Backend, controller: Controller[C], period_s: float, n_ticks: int, stale_s: float
) -> tuple[SimClock | PacedClock, Controller[C], LinkGuard[C] | None]:
    """A simulated backend: ticks back to back (``SimClock``), the controller as it is. A
    remote robot runs by itself: ticks on the wall clock (``PacedClock``, sleeping through
    the slack) and the controller behind a :class:`LinkGuard`."""
    if isinstance(backend, SimulatedBackend):
        return SimClock(period_s, n_ticks), controller, None
    clock = PacedClock(
        period_s,
        rest_s=0.0,
        max_cpu_share=1.0,
        spin=False,
        max_ticks=n_ticks,
        time_scale=remote_time_scale(backend),
    )
    guard = LinkGuard(controller, backend, stale_s)  # type: ignore[arg-type]
    return clock, guard, guard


def remote_report(
    name: str, backend: Backend, guard: LinkGuard, clock: PacedClock, heap: HeapWatch | None = None
) -> dict:
    """The report fields of a run on a remote robot: the link's figures (round trips,
    rejected messages, the robot's mode), the guard's alarms and the paced loop's misses
    (with the garbage collections per generation during the loop, given its ``heap``)."""
    status = backend.link_status() if hasattr(backend, "link_status") else {}
    return {
        "backend": name,
        "link": status | {"alarms": dataclasses.asdict(guard.alarms)},
        "paced": {
            "ticks": clock.ticks,
            "deadline_misses": clock.deadline_misses,
            "skipped_periods": clock.skipped_periods,
            "time_scale": clock.time_scale,
            "work_us": clock.timing().get("work_us"),
            "gc_collections": None if heap is None else heap.collections(),
        },
    }
