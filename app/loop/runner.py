"""The one control loop: source → controller → backend → sinks, on a clock.

Every entry point (``replay``, ``walk``, ``serve``, the benchmarks) runs its ticks
here; what differs between them is which parts they plug in:

- a **source** gives the controller's input for the tick (an operator frame, a
  velocity command, ...): ``source(t) -> C``;
- a **controller** (:class:`Controller`) turns the measured state and that input into a
  joint command;
- a **backend** (:class:`~app.backends.base.Backend`) takes the command; a simulated one
  is advanced by the tick's period;
- **sinks** (:class:`TickSink`) get one :class:`TickRecord` per tick (metrics, recorders,
  the console's snapshots, telemetry); a sink may end the run (a fall, an e-stop request);
- a **clock** (:mod:`app.loop.clocks`) paces the ticks: as fast as possible, or to the
  wall clock.

On a simulated backend the state is read once per tick, after the backend has advanced:
that reading is the record's ``after`` and the next tick's ``state`` (nothing moves in
between). On a real robot time passes by itself, so each tick reads the freshest sample
at its start (``state``) and again once the command is sent (``after``).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Generic, Protocol, TypeVar

from app.backends.base import Backend, SimulatedBackend
from app.loop.clocks import Clock
from app.loop.interrupts import DeferredSignals
from lta_control.controller import Controller
from lta_control.types import JointCommand, MeasuredState

C = TypeVar("C")
C_contra = TypeVar("C_contra", contravariant=True)


@dataclass
class TickRecord(Generic[C]):
    """One tick as the sinks see it.

    t: controller time at the tick's start, s. state: the measured state the controller
    used; command: the source's input; sent: the command the backend applied (clipped);
    after: the measured state at the tick's end (one period later on a simulator).
    info: the controller's own record of the tick (its ``last_tick``: e.g.
    :class:`~lta_control.teleop.tick_record.TeleopTick`), None where it keeps none.
    """

    i: int
    t: float
    state: MeasuredState
    command: C
    sent: JointCommand
    after: MeasuredState
    info: object | None = None


class TickSink(Protocol[C_contra]):
    """Consumes the loop's records; ``on_tick`` returns True to end the run."""

    def on_tick(self, rec: TickRecord[C_contra]) -> bool: ...


class ControlLoop(Generic[C]):
    """Runs ``controller`` on ``backend`` fed by ``source``, timed by ``clock``."""

    def __init__(
        self,
        backend: Backend,
        controller: Controller[C],
        source: Callable[[float], C],
        clock: Clock,
        sinks: Sequence[TickSink[C]] = (),
    ) -> None:
        self.backend, self.controller, self.source = backend, controller, source
        self.clock, self.sinks = clock, tuple(sinks)
        self.ticks = 0

    def run(self) -> None:
        """Tick until the clock or a sink ends the run. SIGINT and SIGTERM take effect
        between ticks (:mod:`app.loop.interrupts`)."""
        with DeferredSignals() as signals:
            self._run(signals)

    def _run(self, signals: DeferredSignals) -> None:
        backend, controller, source, clock, sinks = (
            self.backend,
            self.controller,
            self.source,
            self.clock,
            self.sinks,
        )
        advance = backend.advance if isinstance(backend, SimulatedBackend) else None
        dt = clock.period_s
        state = backend.read()
        clock.start()
        while clock.begin_tick():
            t = clock.t
            if advance is None:
                state = backend.read()
            command = source(t)
            sent = backend.send(controller.step(t, state, command))
            if advance is not None:
                advance(dt)
            after = backend.read()
            clock.end_work()
            rec = TickRecord(
                self.ticks, t, state, command, sent, after, getattr(controller, "last_tick", None)
            )
            self.ticks += 1
            stop = False
            for sink in sinks:
                stop = sink.on_tick(rec) or stop
            if stop:
                break
            if signals.pending:
                signals.deliver()
            state = after
            clock.wait()
