"""A robot over Zenoh: the console end of the link (``docs/wire.md``).

Implements :class:`~app.backends.base.Backend` (not ``SimulatedBackend``: the robot's time
passes by itself). ``connect`` waits for the robot's liveliness token, asks its INFO and
refuses to go on when its joint names disagree with the description, subscribes to its
state, and claims control (refused, with the holder's name, while another console holds
it; ``view_only`` never claims). ``send`` publishes each command express / real-time /
drop; ``read`` returns the newest accepted state. State older than ``stale_s`` (by this
side's receive clock) is a dropped link: :meth:`state_age_s` tells the loop's guard.

Drawing: the robot's bodies come from the description's MuJoCo model, posed (kinematics
only, never stepped) at the measured configuration, as RViz draws a URDF from joint states.
"""

from __future__ import annotations

import threading
import time

import numpy as np
import zenoh

from app.backends import wire
from app.backends.base import BackendMode, BodyPoses, SceneDescription
from app.backends.mujoco_sim import MujocoSim
from app.backends.options import BackendOptions
from app.backends.wire_filter import Rejected, SequenceFilter, Verdict
from app.backends.zenoh_session import Keys, control_publisher, default_console_name, open_session
from lta_control.errors import LtaError
from lta_control.types import JointCommand, MeasuredState
from robots.description import RobotDescription

_MODES = {
    wire.WireMode.RUN: BackendMode.RUN,
    wire.WireMode.DAMPING: BackendMode.DAMPING,
    wire.WireMode.HOLD: BackendMode.HOLD,
}


class RobotLinkError(LtaError):
    """The robot cannot be driven over the link (unreachable, joint names or counts
    disagree, control held by another console); the message says which and how."""


class ZenohBackend:
    """The console end of the robot link for ``desc`` under ``lta/<robot_id>/``."""

    def __init__(self, desc: RobotDescription, q0: np.ndarray, opts: BackendOptions) -> None:
        self.desc, self.opts = desc, opts
        self.keys = Keys(opts.robot_id or desc.name)
        self._names = tuple(j.name for j in desc.joints)
        n = self.n = len(self._names)
        self._lower = np.array([j.lower for j in desc.joints])
        self._upper = np.array([j.upper for j in desc.joints])
        self.session_id = int.from_bytes(np.random.default_rng().bytes(4), "little") or 1
        self.console = opts.console or default_console_name()
        self.rejected = Rejected()
        self._filter = SequenceFilter()
        self._latest: tuple[bytes, float] | None = None  # newest accepted STATE, its arrival
        self._decoded: tuple[bytes, wire.StateMessage] | None = None
        self._robot_alive = threading.Event()
        self.robot_session: int | None = None
        self.info: wire.RobotInfo | None = None
        self.holds_control = False
        self.holder: str | None = None
        self.states = 0
        self._cmd_enc = wire.CommandEncoder(n, self.session_id)
        self._mode_seq = 0
        self._echo = 0  # newest echoed command seq seen
        self._rtt = np.zeros(1 << 16)  # command → state round trips, s (ring)
        self.rtt_count = 0
        self._view = MujocoSim(desc, q0)  # kinematics only, for drawing
        self._z: zenoh.Session | None = None
        self._decl: list = []

    # -- Backend ----------------------------------------------------------------------------
    @property
    def joint_names(self) -> tuple[str, ...]:
        return self._names

    @property
    def mode(self) -> BackendMode:
        d = self._decode()
        return BackendMode.HOLD if d is None else _MODES[d.mode]

    def connect(self) -> None:
        if self._z is not None:
            return
        o, k = self.opts, self.keys
        z = self._z = open_session(o)
        self._token = z.liveliness().declare_token(k.alive_console(self.session_id))
        self._decl.append(z.liveliness().declare_subscriber(k.alive_robot, self._on_robot, history=True))
        where = ", ".join(o.connect or o.listen) or "the configured endpoints"
        if not self._robot_alive.wait(o.connect_timeout_s):
            self.close()
            raise RobotLinkError(
                f"no robot {k.robot_id!r} (liveliness {k.alive_robot}) on {where} "
                f"within {o.connect_timeout_s:g} s: is robot-sim / the bridge running there?"
            )
        self.info = info = self._ask_info()
        self._check_joints(info)
        self.robot_session = info.session
        self._filter.follow(info.session)
        self._decl.append(z.declare_subscriber(k.state, self._on_state))
        self._pub_cmd = control_publisher(z, k.cmd)
        self._pub_mode = control_publisher(z, k.mode)
        deadline = time.monotonic() + o.connect_timeout_s
        while self._latest is None:
            if time.monotonic() > deadline:
                self.close()
                raise RobotLinkError(f"robot {k.robot_id!r} answered INFO but published no state")
            time.sleep(0.005)
        if not o.view_only:
            self._claim()

    def _ask_info(self) -> wire.RobotInfo:
        assert self._z is not None
        for reply in self._z.get(self.keys.info, timeout=self.opts.connect_timeout_s):
            if reply.ok is not None:
                try:
                    return wire.decode_info(reply.ok.payload.to_bytes())
                except wire.WireError as exc:
                    self.close()
                    raise RobotLinkError(f"robot {self.keys.robot_id!r}: bad INFO reply: {exc}") from exc
        self.close()
        raise RobotLinkError(f"robot {self.keys.robot_id!r} did not answer {self.keys.info}")

    def _check_joints(self, info: wire.RobotInfo) -> None:
        if info.joint_names == self._names:
            return
        ours, theirs = self._names, info.joint_names
        missing = [j for j in ours if j not in theirs]
        extra = [j for j in theirs if j not in ours]
        why = (
            f"{len(theirs)} joints, {self.desc.name} has {len(ours)}"
            if len(theirs) != len(ours)
            else "same count"
        )
        if not missing and not extra:
            why += ", same names in another order"
        self.close()
        raise RobotLinkError(
            f"robot {self.keys.robot_id!r} ({info.robot}) reports joints that disagree with "
            f"the {self.desc.name} description ({why}); missing there: {missing[:6]}, unknown "
            f"here: {extra[:6]}. Refusing to start: check --robot on both sides."
        )

    def _claim(self) -> None:
        assert self._z is not None
        stamp = time.monotonic()
        msg = wire.encode_claim(wire.ClaimAction.CLAIM, self.console, self.n, self.session_id, stamp)
        malformed: wire.WireError | None = None
        for reply in self._z.get(self.keys.claim, payload=msg, timeout=self.opts.connect_timeout_s):
            if reply.ok is None:
                continue
            try:
                r = wire.decode_claim_reply(reply.ok.payload.to_bytes())
            except wire.WireError as exc:  # skipped: another reply may be valid
                malformed = exc
                continue
            self.holder = r.holder
            if r.granted:
                self.holds_control = True
                return
            self.close()
            raise RobotLinkError(
                f"robot {self.keys.robot_id!r} is controlled by {r.holder!r} (session "
                f"{r.holder_session:08x}); one controller at a time: connect view-only, or "
                f"stop that console first"
            )
        self.close()
        if malformed is not None:
            raise RobotLinkError(
                f"robot {self.keys.robot_id!r} answered the control claim with a malformed reply: {malformed}"
            )
        raise RobotLinkError(f"robot {self.keys.robot_id!r} did not answer the control claim")

    def close(self) -> None:
        z = self._z
        if z is None:
            return
        if self.holds_control:
            msg = wire.encode_claim(
                wire.ClaimAction.RELEASE, self.console, self.n, self.session_id, time.monotonic()
            )
            try:
                for _ in z.get(self.keys.claim, payload=msg, timeout=1.0):
                    pass
            except zenoh.ZError:
                pass
            self.holds_control = False
        for d in self._decl:
            d.undeclare()
        self._decl.clear()
        self._token.undeclare()
        self._z = None
        z.close()

    def __enter__(self) -> ZenohBackend:
        self.connect()
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def read(self) -> MeasuredState:
        """The newest accepted state (its arrays are the message's, read-only)."""
        d = self._decode()
        assert d is not None, "ZenohBackend.read before connect"
        return d.state

    def send(self, cmd: JointCommand) -> JointCommand:
        """Clip to the joint range and publish (a view-only console publishes nothing)."""
        q = np.minimum(np.maximum(cmd.q, self._lower), self._upper)
        sent = JointCommand(q=q, dq=cmd.dq, tau_ff=cmd.tau_ff, kp=cmd.kp, kd=cmd.kd)
        if self.holds_control:
            self._pub_cmd.put(self._cmd_enc.encode(sent, time.monotonic()))
        return sent

    def scene(self) -> SceneDescription:
        return self._view.scene()

    def body_poses(self) -> BodyPoses:
        d = self._decode()
        if d is not None:
            self._view.set_state(d.state.configuration())
        return self._view.body_poses()

    # -- the link ----------------------------------------------------------------------------
    def state_age_s(self) -> float:
        """Seconds since the newest accepted state arrived (this side's clock)."""
        latest = self._latest
        return float("inf") if latest is None else time.monotonic() - latest[1]

    def trip_reason(self) -> wire.TripReason:
        """Why the robot last went to damping (as its newest state says)."""
        d = self._decode()
        return wire.TripReason.NONE if d is None else d.reason

    @property
    def time_scale(self) -> float:
        """Robot seconds per wall second, from the robot's INFO (1 before connect)."""
        return 1.0 if self.info is None else self.info.time_scale

    @property
    def robot_alive(self) -> bool:
        return self._robot_alive.is_set()

    def request_mode(self, mode: wire.WireMode) -> None:
        """E-stop (DAMPING, any console) or re-engage (RUN, the holder only)."""
        self._mode_seq += 1
        self._pub_mode.put(wire.encode_mode(mode, self.n, self.session_id, self._mode_seq, time.monotonic()))

    def rtt_s(self) -> np.ndarray:
        """The command → state round trips measured so far (the last 65 536), s."""
        return self._rtt[: min(self.rtt_count, self._rtt.size)].copy()

    def link_status(self) -> dict:
        rtt = self.rtt_s() * 1e3
        return {
            "robot_id": self.keys.robot_id,
            "console": self.console,
            "holds_control": self.holds_control,
            "holder": self.holder,
            "robot_alive": self.robot_alive,
            "robot_mode": self.mode.value,
            "state_age_ms": self.state_age_s() * 1e3,
            "states": self.states,
            "rejected": self.rejected.to_json(),
            "rtt_ms": {
                "n": int(rtt.size),
                "median": float(np.median(rtt)) if rtt.size else None,
                "p99": float(np.percentile(rtt, 99)) if rtt.size else None,
            },
        }

    def _decode(self) -> wire.StateMessage | None:
        latest = self._latest
        if latest is None:
            return None
        cached = self._decoded
        if cached is not None and cached[0] is latest[0]:
            return cached[1]
        msg = wire.decode_state(latest[0], self.n)  # validated on arrival: cannot fail here
        self._decoded = (latest[0], msg)
        return msg

    def _on_state(self, sample: zenoh.Sample) -> None:
        now = time.monotonic()
        buf = sample.payload.to_bytes()
        try:
            msg = wire.decode_state(buf, self.n)
        except wire.WireError:
            self.rejected.malformed += 1
            return
        h = msg.header
        v = self._filter.check(h.session, h.seq)
        if v is not Verdict.ACCEPT:
            self.rejected.count(v)
            return
        self.states += 1
        self._decoded = (buf, msg)
        self._latest = (buf, now)
        if msg.cmd_seq > self._echo and msg.holder == self.session_id:
            self._echo = msg.cmd_seq
            self._rtt[self.rtt_count % self._rtt.size] = now - msg.cmd_stamp
            self.rtt_count += 1

    def _on_robot(self, sample: zenoh.Sample) -> None:
        if sample.kind == zenoh.SampleKind.PUT:
            self._robot_alive.set()
        else:
            self._robot_alive.clear()
