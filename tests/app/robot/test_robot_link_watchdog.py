"""The robot end of the link on an injected clock: the watchdog, a vanished holder and a
held set-point, tick by tick. A real :class:`RobotLink` (its own Zenoh session, nobody
connected) runs in the test's thread on a fake clock that its own sleep moves on; the
Zenoh callbacks are handed messages the wire module encodes, at chosen ticks. So every
time here is the link's own clock, exact and the same on any host; how fast the robot
reacts on a real host is measured in ``bench/zenoh_rtt.py`` (``kill_reaction_ms``)."""

from __future__ import annotations

from dataclasses import dataclass
from types import SimpleNamespace

import numpy as np
import pytest
import zenoh
from serve_helpers import free_port

from app.backends import wire
from app.backends.options import BackendOptions
from app.robot.robot_link import RobotLink, RobotLinkConfig
from app.robot.robot_sim import home_configuration
from lta_control.types import JointCommand, MeasuredState
from robots import registry

DESC = registry.get("b1_z1")
J = DESC.joints
N = len(J)
KP, KD = tuple(x.kp for x in J), tuple(x.kd for x in J)
SESSION = 0x5EED


class _Clock:
    """The link's clock: it moves only when the link sleeps through a period's slack."""

    def __init__(self) -> None:
        self.t = 50.0

    def __call__(self) -> float:
        return self.t

    def sleep(self, s: float) -> None:
        self.t += s


class _RecordingIO:
    """Stand-in hardware: records every set-point the link applies, with the link's time."""

    def __init__(self, clock: _Clock) -> None:
        q = home_configuration(DESC)
        z3 = np.zeros(3)
        self.state = MeasuredState(
            0.0, q[:3], q[3:7], z3, z3, q[7:].copy(), np.zeros(N), np.ones(4, dtype=bool)
        )
        self.clock = clock
        self.applied: list[tuple[float, np.ndarray, np.ndarray, np.ndarray]] = []  # t, q, q̇, kp

    @property
    def joint_names(self) -> tuple[str, ...]:
        return tuple(j.name for j in J)

    def read(self) -> MeasuredState:
        return self.state

    def apply(self, cmd: JointCommand) -> None:
        self.applied.append((self.clock(), cmd.q.copy(), cmd.dq.copy(), np.asarray(cmd.kp).copy()))

    def step(self) -> None:
        pass


@dataclass
class _Query:
    payload: SimpleNamespace

    def reply(self, key: str, buf: bytes) -> None:
        self.answer = buf

    def reply_err(self, buf: bytes) -> None:
        self.answer = None


def _payload(buf: bytes) -> SimpleNamespace:
    return SimpleNamespace(to_bytes=lambda: buf)


def _link(watchdog_s: float, time_scale: float = 1.0) -> tuple[RobotLink, _RecordingIO, _Clock]:
    """A real RobotLink (no ramp) on the fake clock, claimed by the session ``SESSION``."""
    clock = _Clock()
    io = _RecordingIO(clock)
    lim = {"q_lower": tuple(x.lower for x in J), "q_upper": tuple(x.upper for x in J)}
    cfg = RobotLinkConfig(
        "b1_z1", watchdog_s=watchdog_s, ramp_s=0.0, kp=KP, kd=KD, time_scale=time_scale, **lim
    )
    link = RobotLink(
        io, cfg, BackendOptions(listen=(f"tcp/127.0.0.1:{free_port()}",)), clock=clock, sleep=clock.sleep
    )
    q = _Query(_payload(wire.encode_claim(wire.ClaimAction.CLAIM, "test", N, SESSION, 0.0)))
    link._on_claim(q)
    assert wire.decode_claim_reply(q.answer).granted
    return link, io, clock


def _run(link: RobotLink, script) -> list[float]:
    """Run the link's loop in this thread; after tick i, ``script(i)`` (True: stop).
    Returns each tick's time on the link's clock (taken after the tick's apply)."""
    times: list[float] = []

    def on_tick() -> None:
        times.append(link._clock())
        if script(len(times) - 1):
            link.stop()

    try:
        link.run(on_tick)
    finally:
        link.close()
    return times


def _stand() -> JointCommand:
    q = home_configuration(DESC)[7:]
    return JointCommand(q, np.zeros(N), np.zeros(N), np.array(KP), np.array(KD))


def test_the_watchdog_damps_on_the_first_period_past_its_limit_and_counts_one_trip():
    """Commands every tick for 100 ticks, then none (a killed console): the robot runs on
    them, and damps on the first tick more than ``watchdog_s`` after the last one arrived."""
    link, io, clock = _link(watchdog_s=0.05)
    enc, cmd, sent = wire.CommandEncoder(N, SESSION), _stand(), []

    def script(i: int) -> bool:
        if 1 <= i <= 100:
            link._on_cmd(SimpleNamespace(payload=_payload(enc.encode(cmd, 0.0))))
            sent.append(clock())
        return link.mode is wire.WireMode.DAMPING and i > 200

    _run(link, script)
    assert link.commands == 100 and link.watchdog_trips == 1 and link.estops == 0
    assert link.reason is wire.TripReason.WATCHDOG
    period_ms = 1e3 / link.cfg.rate_hz
    assert 50.0 < link.last_trip_reaction_ms <= 50.0 + period_ms + 1e-6
    # in order: hold, then the commands' set-points, then damping (kp 0) from the trip on
    kinds = ["damp" if not kp.any() else "run" if t > sent[0] else "hold" for t, _, _, kp in io.applied]
    first_damp = kinds.index("damp")
    assert kinds[:first_damp] == sorted(kinds[:first_damp], key=["hold", "run"].index)
    assert set(kinds[first_damp:]) == {"damp"} and kinds.count("run") >= 100
    t_trip = io.applied[first_damp][0]
    assert (t_trip - sent[-1]) * 1e3 == pytest.approx(link.last_trip_reaction_ms)  # from the last arrival
    assert all(t - sent[-1] <= 0.05 for t, *_ in io.applied[:first_damp])


def test_a_vanished_holder_damps_on_the_next_period():
    """The holder's liveliness token goes (its process died) while its commands flow: the
    next tick damps, counted as a watchdog trip (not an e-stop), and control is free."""
    link, io, clock = _link(watchdog_s=0.05)
    enc, cmd, lost = wire.CommandEncoder(N, SESSION), _stand(), []

    def script(i: int) -> bool:
        if not lost:
            link._on_cmd(SimpleNamespace(payload=_payload(enc.encode(cmd, 0.0))))
        if i == 40:
            key = f"{link.keys.alive_console(SESSION)}"
            link._on_console(SimpleNamespace(key_expr=key, kind=zenoh.SampleKind.DELETE))
            lost.append(clock())
        return i > 60

    _run(link, script)
    assert link.holder is None and link.watchdog_trips == 1 and link.estops == 0
    assert link.reason is wire.TripReason.HOLDER_LOST
    first_damp = next(k for k, (*_, kp) in enumerate(io.applied) if not kp.any())
    t_trip = io.applied[first_damp][0]
    period = 1.0 / link.cfg.rate_hz
    assert 0.0 < t_trip - lost[0] <= period + 1e-9  # the tick after the token went
    assert link.last_trip_reaction_ms <= 1e3 * period + 1e-6  # the last command came a tick before
    assert all(not kp.any() for *_, kp in io.applied[first_damp:])


def _hold_until_damping(q: np.ndarray, dq: np.ndarray, watchdog_s: float, time_scale: float = 1.0):
    """One command (q, q̇) at tick 1, then silence until the robot's watchdog damps.
    Returns (link, io, arrival time of the command, INFO's reply)."""
    link, io, clock = _link(watchdog_s, time_scale)
    info = _Query(_payload(b""))
    link._on_info(info)
    cmd = JointCommand(q, dq, np.zeros(N), np.array(KP), np.array(KD))
    arrived = []

    def script(i: int) -> bool:
        if i == 1:
            link._on_cmd(SimpleNamespace(payload=_payload(wire.CommandEncoder(N, SESSION).encode(cmd, 0.0))))
            arrived.append(clock())
        return link.mode is wire.WireMode.DAMPING

    _run(link, script)
    return link, io, arrived[0], wire.decode_info(info.answer)


def _held(io: _RecordingIO, t_arr: float) -> list[tuple[float, np.ndarray, np.ndarray]]:
    """The set-points applied from the command (not hold, not damping)."""
    return [(t, aq, adq) for t, aq, adq, kp in io.applied if t > t_arr and kp.any()]


def test_a_command_held_through_a_console_stall_never_carries_a_joint_past_its_limit():
    """The robot moves a held set-point on along q̇_d (latency compensation); a command at a
    limit with an outward velocity, then silence (a stalled console), must stop at the limit
    with the outward velocity target dropped, until the watchdog damps."""
    io0 = _RecordingIO(_Clock())
    k = next(i for i, x in enumerate(J) if x.name.endswith("calf_joint"))
    q, dq = io0.state.q.copy(), np.zeros(N)
    q[k], dq[k] = J[k].upper - 1e-3, 2.0  # 1 mrad inside, moving out at 2 rad/s
    q[0], dq[0] = J[0].lower + 1e-3, -2.0
    link, io, t_arr, _ = _hold_until_damping(q, dq, watchdog_s=0.2)
    held = _held(io, t_arr)
    # held for every period of the watchdog's 0.2 s on the link's clock, none past it
    period = 1.0 / link.cfg.rate_hz
    assert abs(len(held) - 0.2 / period) <= 1 and all(t - t_arr <= 0.2 for t, _, _ in held)
    assert max(aq[k] for _, aq, _ in held) == J[k].upper and min(aq[0] for _, aq, _ in held) == J[0].lower
    at_limit = [adq for _, aq, adq in held if aq[k] == J[k].upper]
    assert at_limit and all(adq[k] == 0.0 and adq[0] == 0.0 for adq in at_limit)
    assert all(J[i].lower <= aq[i] <= J[i].upper for _, aq, _ in held for i in range(N))


def test_a_slowed_robot_moves_a_held_set_point_on_robot_time():
    """``time_scale`` < 1 (robot-sim slower than real time): the held command's set-point
    moves along q̇_d by robot time, ``q̇ · age · scale``, so in the wall seconds before the
    watchdog trips it travels ``scale`` times as far as on a real-time robot."""
    k = int(np.argmax([x.upper - x.lower for x in J]))  # room for 0.2 rad either way
    watchdog, travel = 0.4, {}  # rad of travel per time scale
    for scale in (1.0, 0.5):
        q, dq = _RecordingIO(_Clock()).state.q.copy(), np.zeros(N)
        q[k], dq[k] = 0.5 * (J[k].lower + J[k].upper), 0.5  # rad, rad/s
        link, io, t_arr, info = _hold_until_damping(q, dq, watchdog, time_scale=scale)
        assert info.time_scale == scale  # INFO tells the console
        held = _held(io, t_arr)
        travel[scale] = max(aq[k] - q[k] for _, aq, _ in held)
        # the last held tick: within one (wall) period before the watchdog's limit
        wall_period = 1.0 / (link.cfg.rate_hz * scale)
        assert 0.5 * scale * (watchdog - wall_period) - 1e-9 < travel[scale] <= 0.5 * scale * watchdog + 1e-9
