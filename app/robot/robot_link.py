"""The robot end of the link: Zenoh in, joint commands out, watchdog, one controller.

:class:`RobotLink` is the same for the simulated robot (``lta-console robot-sim``) and a
real one (``app/robot/bridge_template.py``): it owns the Zenoh session, answers INFO and
CLAIM queries, filters commands (stale / duplicate / out-of-order / malformed / not the
holder: counted and dropped), runs the mode machine and the watchdog, and publishes the
state. What moves the joints is a :class:`RobotIO` (the simulator, or a vendor SDK).

Modes (``docs/wire.md``): **hold** at start and after a re-engage (PD on the pose the robot
had then, the description's gains); **run** once a valid command of the holder arrives
(the set-point blends from where the robot is to the command over ``ramp_s``, so
re-engaging never jumps); **damping** (kp = 0, kd only) when no valid command arrived for
``watchdog_s`` in run, on an e-stop from any console, or when the holder's liveliness
token vanishes. Damping is left only by the holder's MODE run (re-engage) → hold.

Zenoh callbacks only validate and hand over (the latest command, flags); the loop thread
does everything else.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Protocol

import numpy as np
import zenoh

from app.backends import wire
from app.backends.options import BackendOptions
from app.backends.wire_filter import Rejected, SequenceFilter, Verdict
from app.backends.zenoh_session import Keys, open_session, state_publisher
from lta_control.types import JointCommand, MeasuredState


class RobotIO(Protocol):
    """What the link drives: the simulator, or a robot through its vendor SDK."""

    @property
    def joint_names(self) -> tuple[str, ...]: ...

    def read(self) -> MeasuredState:
        """The newest measured state (robot time ``t``, s)."""
        ...

    def apply(self, cmd: JointCommand) -> None:
        """Hold ``cmd`` as the joints' PD set-point from now on (the one vendor call)."""
        ...

    def step(self) -> None:
        """One control period of the robot (the simulator: one physics step)."""
        ...


@dataclass(frozen=True)
class RobotLinkConfig:
    """robot_id: the key prefix ``lta/<robot_id>/``. rate_hz: loop and state rate.
    watchdog_s: run → damping after this long without a valid command. ramp_s: the blend
    into a command after hold. kp, kd: the hold gains; damping uses kd alone. q_lower,
    q_upper: the joints' position limits (rad or m, joint order); every set-point the robot
    applies is clipped into them, its velocity target zeroed where clipped (empty: no limits,
    for a vendor layer that clips itself). time_scale: robot seconds per wall second (1 on a
    real robot; a simulated one may run slower on a host too slow to keep up, and tells the
    console in INFO): the loop ticks every ``1 / (rate_hz · time_scale)`` wall seconds, and the
    held command's extrapolation and the ramp run on robot time. The watchdog is in wall
    seconds: it guards the link, whose messages travel in wall time."""

    robot_id: str
    rate_hz: float = 1000.0
    time_scale: float = 1.0
    watchdog_s: float = 0.05
    ramp_s: float = 0.5
    kp: tuple[float, ...] = ()
    kd: tuple[float, ...] = ()
    q_lower: tuple[float, ...] = ()
    q_upper: tuple[float, ...] = ()


class RobotLink:
    """Serves one robot over Zenoh; :meth:`run` is its real-time loop."""

    def __init__(
        self,
        io: RobotIO,
        cfg: RobotLinkConfig,
        opts: BackendOptions,
        clock: Callable[[], float] = time.monotonic,
        sleep: Callable[[float], None] = time.sleep,
    ) -> None:
        """``clock`` (s) times the watchdog, the arrivals and the loop's periods, ``sleep``
        waits through each period's slack: the monotonic clock and a real sleep unless a
        test drives its own."""
        self.io, self.cfg = io, cfg
        self._clock, self._sleep = clock, sleep
        self.names = tuple(io.joint_names)
        n = self.n = len(self.names)
        if not 0.0 < cfg.time_scale <= 1.0:
            raise ValueError(f"time scale {cfg.time_scale:g}: robot seconds per wall second, in (0, 1]")
        self.kp, self.kd = np.asarray(cfg.kp, float), np.asarray(cfg.kd, float)
        if self.kp.shape != (n,) or self.kd.shape != (n,):
            raise ValueError(f"hold gains: {n} joints need {n} kp and kd values")
        if cfg.q_lower or cfg.q_upper:
            self.q_lower, self.q_upper = np.asarray(cfg.q_lower, float), np.asarray(cfg.q_upper, float)
            if self.q_lower.shape != (n,) or self.q_upper.shape != (n,):
                raise ValueError(f"joint limits: {n} joints need {n} lower and upper values")
        else:
            self.q_lower, self.q_upper = np.full(n, -np.inf), np.full(n, np.inf)
        self.keys = Keys(cfg.robot_id)
        self.session_id = int.from_bytes(np.random.default_rng().bytes(4), "little") or 1
        self.rejected = Rejected()
        self.not_holder = 0
        self._filter = SequenceFilter(session=0)  # no holder yet: nothing is accepted
        self._lock = threading.Lock()
        self.holder: tuple[int, str] | None = None
        self._latest: tuple[wire.Header, JointCommand, float] | None = None
        self._estop = False
        self._reengage = False
        self._released = False
        self.mode = wire.WireMode.HOLD
        self.watchdog_trips = 0  # run -> damping by the watchdog or a vanished holder
        self.estops = 0
        self.last_trip_reaction_ms: float | None = None
        self.reason = wire.TripReason.NONE
        self._estop_reason = wire.TripReason.ESTOP
        self.ticks = self.overruns = self.commands = 0
        self.robot_t = 0.0
        self.consoles: set[str] = set()
        self._stop = threading.Event()
        self._state_enc = wire.StateEncoder(n, self.session_id)
        self._cmd_ages = np.zeros(1024)  # ms from a command's arrival to its first use
        self._n_ages = 0
        self._t0 = self._clock()
        self._z = open_session(opts)
        z, k = self._z, self.keys
        self._pub_state = state_publisher(z, k.state)
        self._decl = [
            z.declare_subscriber(k.cmd, self._on_cmd),
            z.declare_subscriber(k.mode, self._on_mode),
            z.declare_queryable(k.info, self._on_info),
            z.declare_queryable(k.claim, self._on_claim),
            z.liveliness().declare_subscriber(k.alive_consoles, self._on_console, history=True),
        ]
        self._token = z.liveliness().declare_token(k.alive_robot)

    # -- Zenoh callbacks: validate, hand over ----------------------------------------------
    def _on_cmd(self, sample: zenoh.Sample) -> None:
        now = self._clock()
        buf = sample.payload.to_bytes()
        try:
            h, cmd = wire.decode_cmd(buf, self.n)
        except wire.WireError:
            self.rejected.malformed += 1
            return
        with self._lock:
            holder = self.holder
        if holder is None or h.session != holder[0]:
            self.not_holder += 1
            return
        v = self._filter.check(h.session, h.seq)
        if v is not Verdict.ACCEPT:
            self.rejected.count(v)
            return
        self.commands += 1
        self._latest = (h, cmd, now)

    def _on_mode(self, sample: zenoh.Sample) -> None:
        try:
            h, mode = wire.decode_mode(sample.payload.to_bytes(), self.n)
        except wire.WireError:
            self.rejected.malformed += 1
            return
        if mode is wire.WireMode.DAMPING:
            self._estop_reason = wire.TripReason.ESTOP
            self._estop = True  # from any console: every viewer may stop the robot
            return
        with self._lock:
            if self.holder is not None and h.session == self.holder[0]:
                self._reengage = True
            else:
                self.not_holder += 1

    def _on_info(self, query: zenoh.Query) -> None:
        info = wire.RobotInfo(
            self.session_id,
            self.cfg.robot_id,
            self.names,
            self.cfg.rate_hz,
            self.cfg.watchdog_s,
            self.cfg.time_scale,
        )
        query.reply(self.keys.info, wire.encode_info(info, self._clock()))

    def _on_claim(self, query: zenoh.Query) -> None:
        try:
            h, action, name = wire.decode_claim(query.payload.to_bytes() if query.payload else b"")
        except wire.WireError:
            self.rejected.malformed += 1
            query.reply_err(b"malformed CLAIM")
            return
        with self._lock:
            holder = self.holder
            if action is wire.ClaimAction.CLAIM:
                granted = holder is None or holder[0] == h.session
                if granted:
                    self.holder = holder = (h.session, name)
                    self._filter.follow(h.session)
            else:
                granted = holder is not None and holder[0] == h.session
                if granted:
                    self.holder = holder = None
                    self._filter.follow(0)
                    self._released = True  # a deliberate release: hold, do not damp
        reply = wire.ClaimReply(granted, holder[0] if holder else 0, holder[1] if holder else "")
        query.reply(self.keys.claim, wire.encode_claim_reply(reply, self.session_id, self._clock()))

    def _on_console(self, sample: zenoh.Sample) -> None:
        key = str(sample.key_expr)
        tail = key.rsplit("/", 1)[-1]
        if sample.kind == zenoh.SampleKind.PUT:
            self.consoles.add(tail)
            return
        self.consoles.discard(tail)
        with self._lock:
            if self.holder is not None and f"{self.holder[0]:08x}" == tail:
                self.holder = None
                self._filter.follow(0)
                self._estop_reason = wire.TripReason.HOLDER_LOST
                self._estop = True  # the controller vanished: damp at once

    # -- the loop ----------------------------------------------------------------------------
    def stop(self) -> None:
        self._stop.set()

    def _trip(self, reason: wire.TripReason, since: float | None, now: float) -> None:
        if self.mode is wire.WireMode.DAMPING:
            return
        self.mode = wire.WireMode.DAMPING
        if reason is wire.TripReason.ESTOP:
            self.estops += 1
        else:
            self.watchdog_trips += 1
        self.reason = reason
        self.last_trip_reaction_ms = None if since is None else (now - since) * 1e3

    def run(self, on_tick: Callable[[], None] | None = None) -> None:
        """Until :meth:`stop`: each period take the newest command, run the mode machine
        and the watchdog, apply, step the robot, publish its state."""
        n, io, cfg = self.n, self.io, self.cfg
        scale = cfg.time_scale
        period = 1.0 / (cfg.rate_hz * scale)  # wall seconds per tick
        zeros = np.zeros(n)
        hold_q = io.read().q.copy()
        hold = JointCommand(hold_q, zeros, zeros, self.kp, self.kd)
        io.apply(hold)
        damp = JointCommand(hold_q.copy(), zeros, zeros, zeros, self.kd)
        ramp_from = hold_q.copy()
        q_eff, dq_eff = np.empty(n), np.empty(n)
        clipped = np.empty(n, dtype=bool)
        used: tuple[wire.Header, JointCommand, float] | None = None
        last_valid = None  # arrival time of the newest valid command
        ramp_t0 = 0.0
        echo_seq, echo_stamp = 0, 0.0
        deadline = self._clock()
        while not self._stop.is_set():
            now = self._clock()
            latest = self._latest
            fresh = latest is not None and latest is not used
            if fresh:
                last_valid = latest[2]
            if self._estop:
                self._estop = False
                self._trip(self._estop_reason, last_valid, now)
            if self._released:
                self._released = False
                if self.mode is wire.WireMode.RUN:
                    self.mode = wire.WireMode.HOLD
                    hold_q[:] = io.read().q
                    io.apply(hold)
            m = self.mode
            if m is wire.WireMode.DAMPING:
                if self._reengage:
                    self._reengage = False
                    self.mode = m = wire.WireMode.HOLD
                    hold_q[:] = io.read().q
                    io.apply(hold)
                else:
                    damp.q[:] = io.read().q
                    io.apply(damp)
            if m is wire.WireMode.HOLD:
                self._reengage = False
                if fresh and last_valid is not None and now - last_valid < cfg.watchdog_s:
                    self.mode = m = wire.WireMode.RUN
                    ramp_from[:] = io.read().q
                    ramp_t0 = now
            if m is wire.WireMode.RUN:
                if last_valid is None or now - last_valid > cfg.watchdog_s:
                    self._trip(wire.TripReason.WATCHDOG, last_valid, now)
                    damp.q[:] = io.read().q
                    io.apply(damp)
                elif latest is not None:
                    h, cmd, t_arr = latest
                    if fresh:
                        self._cmd_ages[self._n_ages % self._cmd_ages.size] = (now - t_arr) * 1e3
                        self._n_ages += 1
                    # the set-point moves on along q̇_d while the command is held
                    np.multiply(cmd.dq, (now - t_arr) * scale, out=q_eff)
                    q_eff += cmd.q
                    a = (now - ramp_t0) * scale / cfg.ramp_s if cfg.ramp_s > 0 else 1.0
                    if a < 1.0:
                        q_eff *= a
                        q_eff += (1.0 - a) * ramp_from
                    # Never past a limit: a command held through a console stall would
                    # otherwise carry the set-point on along q̇_d beyond the range (measured:
                    # 1.7 mrad past a limit in a starved real-time replay). Where clipped,
                    # the velocity target goes too, or the D term keeps pushing outward.
                    np.copyto(dq_eff, cmd.dq)
                    np.less(q_eff, self.q_lower, out=clipped)
                    clipped |= q_eff > self.q_upper
                    if clipped.any():
                        np.clip(q_eff, self.q_lower, self.q_upper, out=q_eff)
                        dq_eff[clipped] = 0.0
                    io.apply(JointCommand(q_eff, dq_eff, cmd.tau_ff, cmd.kp, cmd.kd))
                    echo_seq, echo_stamp = h.seq, h.stamp
            used = latest
            io.step()
            with self._lock:
                holder = self.holder[0] if self.holder else 0
            m_state = io.read()
            self.robot_t = m_state.t
            msg = self._state_enc.encode(
                m_state, self.mode, holder, echo_seq, echo_stamp, self._clock(), self.reason
            )
            self._pub_state.put(msg)
            self.ticks += 1
            if on_tick is not None:
                on_tick()
            deadline += period
            slack = deadline - self._clock()
            if slack > 0:
                self._sleep(slack)
            elif slack < -period:
                self.overruns += 1
                deadline = self._clock()  # do not run lost periods back to back

    def close(self) -> None:
        self.stop()
        for d in self._decl:
            d.undeclare()
        self._token.undeclare()
        self._pub_state.undeclare()
        self._z.close()

    def status(self) -> dict:
        """What ``GET /state`` of ``robot-sim`` reports."""
        wall = self._clock() - self._t0
        ages = self._cmd_ages[: min(self._n_ages, self._cmd_ages.size)]
        holder = self.holder
        return {
            "robot": self.cfg.robot_id,
            "mode": self.mode.name.lower(),
            "watchdog_ms": self.cfg.watchdog_s * 1e3,
            "watchdog_trips": self.watchdog_trips,
            "last_trip_reaction_ms": self.last_trip_reaction_ms,
            "last_trip_reason": self.reason.name.lower() if self.reason else None,
            "estops": self.estops,
            "rejected": self.rejected.to_json(),
            "not_holder": self.not_holder,
            "holder": None if holder is None else {"session": f"{holder[0]:08x}", "name": holder[1]},
            "consoles": sorted(self.consoles),
            "ticks": self.ticks,
            "overruns": self.overruns,
            "commands": self.commands,
            "robot_time_s": self.robot_t,  # (the loop's; the IO is the loop thread's alone)
            "time_scale": self.cfg.time_scale,
            "rates_hz": {  # per wall second
                "loop": self.ticks / wall if wall > 0 else 0.0,  # = the state messages' rate
                "commands": self.commands / wall if wall > 0 else 0.0,
                "target": self.cfg.rate_hz * self.cfg.time_scale,
            },
            "latency_ms": {
                "cmd_arrival_to_use_median": float(np.median(ages)) if ages.size else None,
                "cmd_arrival_to_use_p99": float(np.percentile(ages, 99)) if ages.size else None,
            },
            "session": f"{self.session_id:08x}",
        }
