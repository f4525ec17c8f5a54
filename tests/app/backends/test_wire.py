"""The wire schema (app/backends/wire.py) and the receive filter (wire_filter.py)."""

from __future__ import annotations

import dataclasses
import struct
import zlib

import numpy as np
import pytest

from app.backends import wire
from app.backends.wire_filter import Rejected, SequenceFilter, Verdict
from lta_control.types import ImuSample, JointCommand, MeasuredState

N = 19


def _state(rng: np.random.Generator) -> MeasuredState:
    return MeasuredState(
        t=12.345,
        base_pos=rng.normal(size=3),
        base_quat=np.array([0.1, 0.2, 0.3, 0.9]),
        base_lin_vel=rng.normal(size=3),
        base_ang_vel=rng.normal(size=3),
        q=rng.normal(size=N),
        dq=rng.normal(size=N),
        foot_contact=np.array([True, False, True, True]),
        tau=rng.normal(size=N),
        imu=ImuSample(gyro=rng.normal(size=3), acc=rng.normal(size=3)),
        foot_force=rng.uniform(0, 100, 4),
    )


def _cmd(rng: np.random.Generator) -> JointCommand:
    return JointCommand(
        q=rng.normal(size=N), dq=rng.normal(size=N), tau_ff=rng.normal(size=N),
        kp=rng.uniform(0, 300, N), kd=rng.uniform(0, 10, N),
    )  # fmt: skip


def _recrc(buf: bytearray) -> bytes:
    struct.pack_into("<I", buf, len(buf) - 4, zlib.crc32(bytes(buf[:-4])))
    return bytes(buf)


def test_state_round_trips_every_field_with_its_echo_and_mode():
    rng = np.random.default_rng(0)
    m = _state(rng)
    enc = wire.StateEncoder(N, session=77)
    buf = enc.encode(m, wire.WireMode.DAMPING, 5, 41, 3.5, 100.25, wire.TripReason.WATCHDOG)
    assert len(buf) == wire.message_len(wire.state_body_len(N))
    msg = wire.decode_state(buf, N)
    assert (msg.header.kind, msg.header.seq, msg.header.session, msg.header.stamp) == (
        wire.Kind.STATE, 1, 77, 100.25)  # fmt: skip
    assert (msg.mode, msg.holder, msg.cmd_seq, msg.cmd_stamp, msg.reason) == (
        wire.WireMode.DAMPING, 5, 41, 3.5, wire.TripReason.WATCHDOG)  # fmt: skip
    s = msg.state
    assert s.t == m.t
    for a, b in [(s.base_pos, m.base_pos), (s.base_quat, m.base_quat), (s.q, m.q), (s.dq, m.dq),
                 (s.tau, m.tau), (s.imu.gyro, m.imu.gyro), (s.foot_force, m.foot_force),
                 (s.base_ang_vel, m.base_ang_vel)]:  # fmt: skip
        np.testing.assert_array_equal(a, b)
    np.testing.assert_array_equal(s.foot_contact, m.foot_contact)
    assert wire.decode_state(enc.encode(m, wire.WireMode.RUN, 0, 0, 0.0, 1.0), N).header.seq == 2


def test_command_round_trips_and_is_little_endian_at_documented_offsets():
    rng = np.random.default_rng(1)
    c = _cmd(rng)
    buf = wire.CommandEncoder(N, session=9).encode(c, stamp=2.0)
    h, d = wire.decode_cmd(buf, N)
    assert (h.kind, h.joints, h.session, h.seq) == (wire.Kind.CMD, N, 9, 1)
    for a, b in [(d.q, c.q), (d.dq, c.dq), (d.tau_ff, c.tau_ff), (d.kp, c.kp), (d.kd, c.kd)]:
        np.testing.assert_array_equal(a, b)
    # docs/wire.md: magic, version, kind, joints at 0..7; q[0] right after the 32-byte header
    assert buf[:4] == b"LTAW" and buf[4] == wire.SCHEMA_VERSION == 2 and buf[5] == 3
    assert struct.unpack_from("<H", buf, 6)[0] == N
    assert struct.unpack_from("<d", buf, 32)[0] == c.q[0]
    assert struct.unpack_from("<d", buf, 32 + 8 * 4 * N)[0] == c.kd[0]


@pytest.mark.parametrize(
    ("mangle", "reason"),
    [
        (lambda b: b[:-1], "bytes"),
        (lambda b: b[:10], "shorter than header"),
        (lambda b: bytes([b[0] ^ 1]) + b[1:], "magic"),
        (lambda b: b[:40] + bytes([b[40] ^ 0xFF]) + b[41:], "CRC"),
        (lambda b: _recrc(bytearray(b[:4] + b"\x01" + b[5:])), "schema version 1"),  # an older peer
        (lambda b: _recrc(bytearray(b[:5] + b"\x63" + b[6:])), "unknown message kind"),
        (lambda b: _recrc(bytearray(b[:6] + struct.pack("<H", N - 1) + b[8:])), "joints"),
        (lambda b: _recrc(bytearray(b[:32] + struct.pack("<d", float("nan")) + b[40:])), "non-finite"),
        (lambda b: _recrc(bytearray(b[:32 + 8 * 3 * N] + struct.pack("<d", -1.0) + b[40 + 8 * 3 * N:])),
         "negative kp"),
        (lambda b: b"", "shorter"),
    ],
)  # fmt: skip
def test_malformed_commands_are_refused_naming_why(mangle, reason):
    buf = wire.CommandEncoder(N, session=1).encode(_cmd(np.random.default_rng(2)), stamp=0.0)
    with pytest.raises(wire.WireError, match=reason):
        wire.decode_cmd(mangle(buf), N)


def test_a_state_is_not_taken_for_a_command_and_non_finite_state_is_refused():
    m = _state(np.random.default_rng(3))
    buf = wire.StateEncoder(N, 1).encode(m, wire.WireMode.RUN, 0, 0, 0.0, 0.0)
    with pytest.raises(wire.WireError, match="expected CMD"):
        wire.decode_cmd(buf, N)
    m.q[3] = np.inf
    with pytest.raises(wire.WireError, match="non-finite"):
        wire.decode_state(wire.StateEncoder(N, 1).encode(m, wire.WireMode.RUN, 0, 0, 0.0, 0.0), N)


def test_info_claim_and_mode_messages_round_trip():
    info = wire.RobotInfo(42, "b1_z1", ("FL_hip_joint", "zé_joint", "gripper"), 1000.0, 0.05)
    assert wire.decode_info(wire.encode_info(info, 1.0)) == info and info.time_scale == 1.0
    slow = dataclasses.replace(info, time_scale=0.5)
    assert wire.decode_info(wire.encode_info(slow, 1.0)).time_scale == 0.5
    for scale in (0.0, 1.5, float("nan")):
        with pytest.raises(wire.WireError, match="time scale"):
            wire.decode_info(wire.encode_info(dataclasses.replace(info, time_scale=scale), 1.0))
    h, action, name = wire.decode_claim(wire.encode_claim(wire.ClaimAction.CLAIM, "laptop-1", 3, 8, 0.0))
    assert (action, name, h.session) == (wire.ClaimAction.CLAIM, "laptop-1", 8)
    reply = wire.ClaimReply(False, 8, "laptop-1")
    assert wire.decode_claim_reply(wire.encode_claim_reply(reply, 42, 0.0)) == reply
    h, mode = wire.decode_mode(wire.encode_mode(wire.WireMode.DAMPING, 3, 8, 5, 0.0), 3)
    assert (mode, h.seq) == (wire.WireMode.DAMPING, 5)
    bad = bytearray(wire.encode_mode(wire.WireMode.RUN, 3, 8, 5, 0.0))
    bad[32] = 2  # a console may not request "hold"
    with pytest.raises(wire.WireError, match="run \\(0\\) or damping"):
        wire.decode_mode(_recrc(bad), 3)
    bad = bytearray(wire.encode_info(info, 1.0))
    bad[-6] = 0xFF  # inside the last name: not UTF-8
    with pytest.raises(wire.WireError, match="UTF-8"):
        wire.decode_info(_recrc(bad))


def test_the_filter_accepts_only_newer_messages_and_counts_the_rest():
    f, rej = SequenceFilter(), Rejected()
    verdicts = [f.check(7, s) for s in (1, 2, 2, 5, 3, 200, 200, 150, 100, 201)]
    assert verdicts == [
        Verdict.ACCEPT, Verdict.ACCEPT, Verdict.DUPLICATE, Verdict.ACCEPT, Verdict.OUT_OF_ORDER,
        Verdict.ACCEPT, Verdict.DUPLICATE, Verdict.OUT_OF_ORDER, Verdict.STALE, Verdict.ACCEPT,
    ]  # fmt: skip
    for v in verdicts:
        rej.count(v)
    assert rej.to_json() == {"stale": 1, "duplicate": 2, "out_of_order": 2, "malformed": 0}
    assert f.check(8, 1000) is Verdict.STALE  # another (earlier) session of the sender
    f.follow(8)
    assert f.check(8, 1) is Verdict.ACCEPT
