"""The robot link's wire schema, version 2: fixed little-endian messages (``docs/wire.md``).

Every message is ``header (32 B) | body | CRC-32 (4 B)``::

    header  <4s B B H I I Q d   magic b"LTAW", schema version, kind, joint count,
                                sender session id, body length (B), sequence number,
                                send time (s, the sender's monotonic clock)
    trailer <I                  CRC-32 (IEEE 802.3, zlib.crc32) of header + body

Bodies (n = joint count; arrays in the robot's joint order, f64 unless said):

- STATE (robot → consoles): robot time, mode u8, contact bits u8, trip reason u8 (why
  the robot last went to damping: 0 none, 1 watchdog, 2 e-stop, 3 holder vanished), pad, holder
  session u32, echoed command seq u64 and its send time (the commander's clock, so a
  console measures round trips on its own clock), base position (3), quaternion x-y-z-w
  (4), linear velocity (3, world), angular velocity (3, world), gyro (3), accelerometer
  (3), foot forces (4, N), then q, q̇, τ (n each).
- CMD (holder → robot): q, q̇, τ_ff, kp, kd (n each).
- MODE (holder → robot): requested mode u8 (0 run: re-engage, 1 damping: e-stop), 7 pad.
- INFO (robot → console, the reply at connect): rate (Hz) f64, watchdog (s) f64, time
  scale f64 (robot seconds per wall second: 1 on a real robot), then the robot name and
  each joint name as u16 length + UTF-8.
- CLAIM (console → robot query) action u8 (1 claim, 2 release) + console name; CLAIM_REPLY:
  granted u8, holder session u32, holder name.

Nothing here imports zenoh: the codec is plain bytes in, typed values out. A message that
fails any check raises :class:`WireError` (callers count and drop it, see
:mod:`app.backends.wire_filter`).
"""

from __future__ import annotations

import enum
import math
import struct
import zlib
from dataclasses import dataclass

import numpy as np

from lta_control.errors import LtaError
from lta_control.types import ImuSample, JointCommand, MeasuredState

SCHEMA_VERSION = 2  # 2: INFO carries the time scale
MAGIC = b"LTAW"
HEADER = struct.Struct("<4sBBHIIQd")
CRC = struct.Struct("<I")
#: STATE's fixed part: robot time, mode, contact bits, trip reason, pad, holder, echoed seq, stamp.
_STATE_FIX = struct.Struct("<dBBBxIQd")
_STATE_VEC = 23  # base pos 3, quat 4, lin vel 3, ang vel 3, gyro 3, acc 3, foot forces 4
_MODE = struct.Struct("<B7x")
_INFO_FIX = struct.Struct("<ddd")
_STR = struct.Struct("<H")
_CLAIM = struct.Struct("<B")
_CLAIM_REPLY = struct.Struct("<BI")
_F8 = np.dtype("<f8")
N_FEET = 4


class Kind(enum.IntEnum):
    """Message kinds (the header's ``kind`` byte)."""

    INFO = 1
    STATE = 2
    CMD = 3
    MODE = 4
    CLAIM = 5
    CLAIM_REPLY = 6


class WireMode(enum.IntEnum):
    """The robot's mode on the wire (= :class:`~app.backends.base.BackendMode`)."""

    RUN = 0
    DAMPING = 1
    HOLD = 2


class TripReason(enum.IntEnum):
    """Why the robot last switched to damping (STATE's reason byte)."""

    NONE = 0
    WATCHDOG = 1
    ESTOP = 2
    HOLDER_LOST = 3


class WireError(LtaError):
    """A message that is not a valid message of this schema and the expected shape (says why)."""


@dataclass(frozen=True)
class Header:
    """A decoded header. stamp: send time, s, on the sender's own monotonic clock."""

    kind: Kind
    joints: int
    session: int
    seq: int
    stamp: float


def state_body_len(n: int) -> int:
    return _STATE_FIX.size + 8 * (_STATE_VEC + 3 * n)


def cmd_body_len(n: int) -> int:
    return 8 * 5 * n


def message_len(body_len: int) -> int:
    return HEADER.size + body_len + CRC.size


def _pack(kind: Kind, joints: int, session: int, seq: int, stamp: float, body: bytes) -> bytes:
    head = HEADER.pack(MAGIC, SCHEMA_VERSION, kind, joints, session, len(body), seq, stamp)
    msg = head + body
    return msg + CRC.pack(zlib.crc32(msg))


def decode_header(buf: bytes | memoryview, joints: int | None = None) -> Header:
    """Check framing (length, magic, version, kind, body length, CRC, joint count when
    ``joints`` is given) and return the header; raises :class:`WireError`."""
    size = len(buf)
    if size < HEADER.size + CRC.size:
        raise WireError(f"{size} bytes: shorter than header + CRC ({HEADER.size + CRC.size})")
    magic, version, kind, n, session, body, seq, stamp = HEADER.unpack_from(buf, 0)
    if magic != MAGIC:
        raise WireError(f"magic {magic!r}, expected {MAGIC!r}")
    if version != SCHEMA_VERSION:
        raise WireError(f"schema version {version}, this side speaks {SCHEMA_VERSION}")
    if size != message_len(body):
        raise WireError(f"{size} bytes, header says body {body} (message {message_len(body)})")
    (crc,) = CRC.unpack_from(buf, size - CRC.size)
    if crc != zlib.crc32(memoryview(buf)[: size - CRC.size]):
        raise WireError("CRC mismatch (corrupted message)")
    try:
        k = Kind(kind)
    except ValueError:
        raise WireError(f"unknown message kind {kind}") from None
    if joints is not None and k in (Kind.STATE, Kind.CMD, Kind.MODE) and n != joints:
        raise WireError(f"{k.name}: {n} joints, this link has {joints}")
    expected = {Kind.STATE: state_body_len(n), Kind.CMD: cmd_body_len(n), Kind.MODE: _MODE.size}.get(k)
    if expected is not None and body != expected:
        raise WireError(f"{k.name}: body {body} bytes, {n} joints need {expected}")
    if not math.isfinite(stamp):
        raise WireError(f"{k.name}: send time {stamp} is not finite")
    return Header(k, n, session, seq, stamp)


# -- STATE ----------------------------------------------------------------------------------
@dataclass
class StateMessage:
    """A decoded STATE: the measurement, the robot's mode and holder, the echoed command."""

    header: Header
    state: MeasuredState
    mode: WireMode
    holder: int
    cmd_seq: int
    cmd_stamp: float
    reason: TripReason = TripReason.NONE


class StateEncoder:
    """Encodes STATE messages for ``n`` joints into one preallocated buffer."""

    def __init__(self, n: int, session: int) -> None:
        self.n, self.session, self.seq = n, session, 0
        body = state_body_len(n)
        self._buf = bytearray(message_len(body))
        self._body = body
        off = HEADER.size + _STATE_FIX.size
        self._vec = np.frombuffer(self._buf, _F8, _STATE_VEC + 3 * n, off)

    def encode(
        self,
        m: MeasuredState,
        mode: WireMode,
        holder: int,
        cmd_seq: int,
        cmd_stamp: float,
        stamp: float,
        reason: TripReason = TripReason.NONE,
    ) -> bytes:
        """One STATE message for ``m`` (the next sequence number), as bytes."""
        self.seq += 1
        n, buf, v = self.n, self._buf, self._vec
        HEADER.pack_into(
            buf, 0, MAGIC, SCHEMA_VERSION, Kind.STATE, n, self.session, self._body, self.seq, stamp
        )
        bits = 0
        for i, c in enumerate(m.foot_contact):
            bits |= int(bool(c)) << i
        _STATE_FIX.pack_into(buf, HEADER.size, m.t, mode, bits, reason, holder, cmd_seq, cmd_stamp)
        v[0:3], v[3:7], v[7:10], v[10:13] = m.base_pos, m.base_quat, m.base_lin_vel, m.base_ang_vel
        imu = m.imu
        if imu is not None:
            v[13:16], v[16:19] = imu.gyro, imu.acc
        else:
            v[13:19] = np.nan
        v[19:23] = m.foot_force if m.foot_force is not None else np.nan
        k = _STATE_VEC
        v[k : k + n] = m.q
        v[k + n : k + 2 * n] = m.dq
        v[k + 2 * n : k + 3 * n] = m.tau if m.tau is not None else np.nan
        end = len(buf) - CRC.size
        CRC.pack_into(buf, end, zlib.crc32(memoryview(buf)[:end]))
        return bytes(buf)


def decode_state(buf: bytes, n: int) -> StateMessage:
    """A STATE message for ``n`` joints (WireError if it is not one, or holds non-finite
    joint or base values)."""
    h = decode_header(buf, n)
    if h.kind is not Kind.STATE:
        raise WireError(f"expected STATE, got {h.kind.name}")
    t, mode, bits, reason, holder, cmd_seq, cmd_stamp = _STATE_FIX.unpack_from(buf, HEADER.size)
    try:
        wmode, wreason = WireMode(mode), TripReason(reason)
    except ValueError:
        raise WireError(f"STATE: unknown mode {mode} or trip reason {reason}") from None
    v = np.frombuffer(buf, _F8, _STATE_VEC + 3 * n, HEADER.size + _STATE_FIX.size)
    k = _STATE_VEC
    if not (math.isfinite(t) and np.isfinite(v[0:13]).all() and np.isfinite(v[k : k + 2 * n]).all()):
        raise WireError("STATE: non-finite time, base or joint values")
    state = MeasuredState(
        t=t,
        base_pos=v[0:3],
        base_quat=v[3:7],
        base_lin_vel=v[7:10],
        base_ang_vel=v[10:13],
        q=v[k : k + n],
        dq=v[k + n : k + 2 * n],
        foot_contact=np.array([(bits >> i) & 1 == 1 for i in range(N_FEET)]),
        tau=v[k + 2 * n : k + 3 * n],
        imu=ImuSample(gyro=v[13:16], acc=v[16:19]),
        foot_force=v[19:23],
    )
    return StateMessage(h, state, wmode, holder, cmd_seq, cmd_stamp, wreason)


# -- CMD ------------------------------------------------------------------------------------
class CommandEncoder:
    """Encodes CMD messages for ``n`` joints into one preallocated buffer."""

    def __init__(self, n: int, session: int) -> None:
        self.n, self.session, self.seq = n, session, 0
        self._body = cmd_body_len(n)
        self._buf = bytearray(message_len(self._body))
        self._vec = np.frombuffer(self._buf, _F8, 5 * n, HEADER.size).reshape(5, n)

    def encode(self, cmd: JointCommand, stamp: float) -> bytes:
        self.seq += 1
        buf, v = self._buf, self._vec
        HEADER.pack_into(
            buf, 0, MAGIC, SCHEMA_VERSION, Kind.CMD, self.n, self.session, self._body, self.seq, stamp
        )
        v[0], v[1], v[2], v[3], v[4] = cmd.q, cmd.dq, cmd.tau_ff, cmd.kp, cmd.kd
        end = len(buf) - CRC.size
        CRC.pack_into(buf, end, zlib.crc32(memoryview(buf)[:end]))
        return bytes(buf)


def decode_cmd(buf: bytes, n: int) -> tuple[Header, JointCommand]:
    """A CMD for ``n`` joints (read-only views into ``buf``); WireError if not finite."""
    h = decode_header(buf, n)
    if h.kind is not Kind.CMD:
        raise WireError(f"expected CMD, got {h.kind.name}")
    v = np.frombuffer(buf, _F8, 5 * n, HEADER.size).reshape(5, n)
    if not np.isfinite(v).all():
        raise WireError("CMD: non-finite set-point, gain or torque")
    if (v[3] < 0).any() or (v[4] < 0).any():
        raise WireError("CMD: negative kp or kd")
    return h, JointCommand(q=v[0], dq=v[1], tau_ff=v[2], kp=v[3], kd=v[4])


# -- MODE, INFO, CLAIM ----------------------------------------------------------------------
def encode_mode(mode: WireMode, n: int, session: int, seq: int, stamp: float) -> bytes:
    return _pack(Kind.MODE, n, session, seq, stamp, _MODE.pack(mode))


def decode_mode(buf: bytes, n: int) -> tuple[Header, WireMode]:
    h = decode_header(buf, n)
    if h.kind is not Kind.MODE:
        raise WireError(f"expected MODE, got {h.kind.name}")
    (mode,) = _MODE.unpack_from(buf, HEADER.size)
    if mode not in (WireMode.RUN, WireMode.DAMPING):
        raise WireError(f"MODE: a console may request run (0) or damping (1), got {mode}")
    return h, WireMode(mode)


def _strings(parts: tuple[str, ...]) -> bytes:
    out = bytearray()
    for s in parts:
        b = s.encode()
        out += _STR.pack(len(b)) + b
    return bytes(out)


def _unpack_fixed(st: struct.Struct, buf: bytes, kind: Kind) -> tuple:
    """The fixed part of a variable-length body, or WireError when the body is shorter."""
    have = len(buf) - CRC.size - HEADER.size
    if have < st.size:
        raise WireError(f"{kind.name}: body of {have} bytes is shorter than its {st.size}-byte fixed part")
    return st.unpack_from(buf, HEADER.size)


def _read_strings(buf: bytes, off: int, end: int, count: int | None) -> list[str]:
    out = []
    while off < end and (count is None or len(out) < count):
        if off + _STR.size > end:
            raise WireError("string length runs past the body")
        (k,) = _STR.unpack_from(buf, off)
        off += _STR.size
        if off + k > end:
            raise WireError("string runs past the body")
        try:
            out.append(bytes(buf[off : off + k]).decode())
        except UnicodeDecodeError as exc:
            raise WireError(f"string is not UTF-8: {exc}") from None
        off += k
    if off != end:
        raise WireError(f"{end - off} bytes after the last string")
    if count is not None and len(out) != count:
        raise WireError(f"expected {count} string(s) in the body, found {len(out)}")
    return out


@dataclass(frozen=True)
class RobotInfo:
    """What the robot says about itself at connect (INFO)."""

    session: int
    robot: str
    joint_names: tuple[str, ...]
    rate_hz: float
    watchdog_s: float
    #: Robot seconds per wall second: 1 on a real robot; a simulated robot may run slower
    #: (``robot-sim --time-scale``), and a console paces its loop to match.
    time_scale: float = 1.0


def encode_info(info: RobotInfo, stamp: float) -> bytes:
    body = _INFO_FIX.pack(info.rate_hz, info.watchdog_s, info.time_scale) + _strings(
        (info.robot, *info.joint_names)
    )
    return _pack(Kind.INFO, len(info.joint_names), info.session, 0, stamp, body)


def decode_info(buf: bytes) -> RobotInfo:
    h = decode_header(buf)
    if h.kind is not Kind.INFO:
        raise WireError(f"expected INFO, got {h.kind.name}")
    rate, watchdog, scale = _unpack_fixed(_INFO_FIX, buf, Kind.INFO)
    if not (math.isfinite(scale) and 0.0 < scale <= 1.0):
        raise WireError(f"INFO: time scale {scale!r} is not in (0, 1]")
    names = _read_strings(buf, HEADER.size + _INFO_FIX.size, len(buf) - CRC.size, None)
    if len(names) != h.joints + 1:
        raise WireError(f"INFO: header says {h.joints} joints, body names {len(names) - 1}")
    return RobotInfo(h.session, names[0], tuple(names[1:]), rate, watchdog, scale)


class ClaimAction(enum.IntEnum):
    CLAIM = 1
    RELEASE = 2


def encode_claim(action: ClaimAction, console: str, n: int, session: int, stamp: float) -> bytes:
    return _pack(Kind.CLAIM, n, session, 0, stamp, _CLAIM.pack(action) + _strings((console,)))


def decode_claim(buf: bytes) -> tuple[Header, ClaimAction, str]:
    h = decode_header(buf)
    if h.kind is not Kind.CLAIM:
        raise WireError(f"expected CLAIM, got {h.kind.name}")
    (action,) = _unpack_fixed(_CLAIM, buf, Kind.CLAIM)
    if action not in (ClaimAction.CLAIM, ClaimAction.RELEASE):
        raise WireError(f"CLAIM: unknown action {action}")
    (name,) = _read_strings(buf, HEADER.size + _CLAIM.size, len(buf) - CRC.size, 1)
    return h, ClaimAction(action), name


@dataclass(frozen=True)
class ClaimReply:
    granted: bool
    holder_session: int
    holder: str


def encode_claim_reply(reply: ClaimReply, session: int, stamp: float) -> bytes:
    body = _CLAIM_REPLY.pack(int(reply.granted), reply.holder_session) + _strings((reply.holder,))
    return _pack(Kind.CLAIM_REPLY, 0, session, 0, stamp, body)


def decode_claim_reply(buf: bytes) -> ClaimReply:
    h = decode_header(buf)
    if h.kind is not Kind.CLAIM_REPLY:
        raise WireError(f"expected CLAIM_REPLY, got {h.kind.name}")
    granted, holder = _unpack_fixed(_CLAIM_REPLY, buf, Kind.CLAIM_REPLY)
    (name,) = _read_strings(buf, HEADER.size + _CLAIM_REPLY.size, len(buf) - CRC.size, 1)
    return ClaimReply(bool(granted), holder, name)
