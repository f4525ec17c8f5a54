"""The messages the wire-page checks compare: the codec's, per kind (:data:`SPECS`: sample
values keyed by the page's field names, the codec's encoder and decoder), and those built from
the page's tables alone (:func:`build_body`, :func:`frame`)."""

from __future__ import annotations

import zlib
from collections.abc import Callable, Iterable
from dataclasses import dataclass

import numpy as np
from wire_page import Page, PageError, ev, header_fields, layout, page_magic, page_version, put, strings_size

from app.backends import wire
from lta_control.types import ImuSample, JointCommand, MeasuredState

SESSION, STAMP = 0x0A0B0C0D, 1234.5
KINDS = ("INFO", "STATE", "CMD", "MODE", "CLAIM", "CLAIM_REPLY")


# -- the codec, per kind --------------------------------------------------------------------------
def _t(a: Iterable[float]) -> tuple[float, ...]:
    return tuple(float(x) for x in a)


def _state_values(n: int) -> dict:
    return {
        "t": 12.5, "mode": 2, "contacts": 0b1011, "trip_reason": 3, "holder": 0xDEADBEEF,
        "cmd_seq": 2**40 + 7, "cmd_stamp": 3.25, "base_pos": (1.0, 2.0, 3.0),
        "base_quat": (0.125, 0.25, 0.375, 0.875), "base_lin_vel": (4.0, 5.0, 6.0),
        "base_ang_vel": (7.0, 8.0, 9.0), "gyro": (10.0, 11.0, 12.0), "acc": (13.0, 14.0, 15.0),
        "foot_force": (16.0, 17.0, 18.0, 19.0), "q": _t(100 + i for i in range(n)),
        "dq": _t(200 + i for i in range(n)), "tau": _t(300 + i for i in range(n)),
    }  # fmt: skip


def _state_encode(v: dict, n: int, count: int) -> list[bytes]:
    a = np.array
    m = MeasuredState(
        t=v["t"], base_pos=a(v["base_pos"]), base_quat=a(v["base_quat"]),
        base_lin_vel=a(v["base_lin_vel"]), base_ang_vel=a(v["base_ang_vel"]),
        q=a(v["q"], float), dq=a(v["dq"], float), tau=a(v["tau"], float),
        foot_contact=a([bool(v["contacts"] >> i & 1) for i in range(wire.N_FEET)]),
        imu=ImuSample(gyro=a(v["gyro"]), acc=a(v["acc"])), foot_force=a(v["foot_force"]),
    )  # fmt: skip
    enc = wire.StateEncoder(n, SESSION)
    mode, reason = wire.WireMode(v["mode"]), wire.TripReason(v["trip_reason"])
    return [
        enc.encode(m, mode, v["holder"], v["cmd_seq"], v["cmd_stamp"], STAMP, reason) for _ in range(count)
    ]


def _state_decode(buf: bytes, n: int) -> dict:
    msg = wire.decode_state(buf, n)
    s = msg.state
    assert s.imu is not None and s.foot_force is not None and s.tau is not None
    return {
        "t": s.t, "mode": int(msg.mode), "contacts": sum(int(c) << i for i, c in enumerate(s.foot_contact)),
        "trip_reason": int(msg.reason), "holder": msg.holder, "cmd_seq": msg.cmd_seq,
        "cmd_stamp": msg.cmd_stamp, "base_pos": _t(s.base_pos), "base_quat": _t(s.base_quat),
        "base_lin_vel": _t(s.base_lin_vel), "base_ang_vel": _t(s.base_ang_vel), "gyro": _t(s.imu.gyro),
        "acc": _t(s.imu.acc), "foot_force": _t(s.foot_force), "q": _t(s.q), "dq": _t(s.dq), "tau": _t(s.tau),
    }  # fmt: skip


def _cmd_values(n: int) -> dict:
    return {k: _t(100 * j + i for i in range(n)) for j, k in enumerate(("q", "dq", "tau_ff", "kp", "kd"), 1)}


def _cmd_encode(v: dict, n: int, count: int) -> list[bytes]:
    enc = wire.CommandEncoder(n, SESSION)
    cmd = JointCommand(*(np.array(v[k], float) for k in ("q", "dq", "tau_ff", "kp", "kd")))
    return [enc.encode(cmd, STAMP) for _ in range(count)]


def _cmd_decode(buf: bytes, n: int) -> dict:
    _, c = wire.decode_cmd(buf, n)
    return {"q": _t(c.q), "dq": _t(c.dq), "tau_ff": _t(c.tau_ff), "kp": _t(c.kp), "kd": _t(c.kd)}


def _mode_encode(v: dict, n: int, count: int) -> list[bytes]:
    # a console numbers its MODE messages 1, 2, 3, ... (ZenohBackend.request_mode)
    return [wire.encode_mode(wire.WireMode(v["mode"]), n, SESSION, i, STAMP) for i in range(1, count + 1)]


def _info_values(n: int) -> dict:
    names = ("b1_z1", *(f"gelenk_{i}_ü" for i in range(n)))
    return {"rate_hz": 1000.0, "watchdog_s": 0.05, "time_scale": 0.5, "names": names}


def _info_encode(v: dict, n: int, count: int) -> list[bytes]:
    names = v["names"]
    info = wire.RobotInfo(SESSION, names[0], names[1:], v["rate_hz"], v["watchdog_s"], v["time_scale"])
    return [wire.encode_info(info, STAMP) for _ in range(count)]


def _info_decode(buf: bytes, n: int) -> dict:
    i = wire.decode_info(buf)
    return {"rate_hz": i.rate_hz, "watchdog_s": i.watchdog_s, "time_scale": i.time_scale,
            "names": (i.robot, *i.joint_names)}  # fmt: skip


def _claim_encode(v: dict, n: int, count: int) -> list[bytes]:
    action = wire.ClaimAction(v["action"])
    return [wire.encode_claim(action, v["console"], n, SESSION, STAMP) for _ in range(count)]


def _claim_decode(buf: bytes, n: int) -> dict:
    _, action, name = wire.decode_claim(buf)
    return {"action": int(action), "console": name}


def _reply_encode(v: dict, n: int, count: int) -> list[bytes]:
    r = wire.ClaimReply(bool(v["granted"]), v["holder_session"], v["holder"])
    return [wire.encode_claim_reply(r, SESSION, STAMP) for _ in range(count)]


def _reply_decode(buf: bytes, n: int) -> dict:
    r = wire.decode_claim_reply(buf)
    return {"granted": int(r.granted), "holder_session": r.holder_session, "holder": r.holder}


@dataclass(frozen=True)
class Spec:
    values: Callable[[int], dict]
    encode: Callable[[dict, int, int], list[bytes]]  # values, n, how many (one stream)
    decode: Callable[[bytes, int], dict]  # raises wire.WireError


SPECS = {
    "STATE": Spec(_state_values, _state_encode, _state_decode),
    "CMD": Spec(_cmd_values, _cmd_encode, _cmd_decode),
    "MODE": Spec(lambda n: {"mode": 1}, _mode_encode, lambda b, n: {"mode": int(wire.decode_mode(b, n)[1])}),
    "INFO": Spec(_info_values, _info_encode, _info_decode),
    "CLAIM": Spec(lambda n: {"action": 2, "console": "alice@laptop:4242"}, _claim_encode, _claim_decode),
    "CLAIM_REPLY": Spec(
        lambda n: {"granted": 1, "holder_session": 0xCAFEF00D, "holder": "bob@hôte:7"},
        _reply_encode,
        _reply_decode,
    ),
}


def outcome(decode: Callable[[bytes, int], dict], buf: bytes, n: int) -> str:
    try:
        decode(buf, n)
    except wire.WireError:
        return "refused"
    except Exception as exc:
        return f"raised {type(exc).__name__} ({exc}), not WireError"
    return "accepted"


# -- messages built from the page's tables alone --------------------------------------------------
def build_body(page: Page, kind: str, values: dict, n: int) -> bytes:
    S = strings_size(values)
    kinds = page.table("Kinds").row(kind)
    body_len = ev(kinds["body_len"], kinds.where, n=n, S=S)
    buf = bytearray(body_len)
    for f in layout(page.body(kind), n=n, S=S):
        if f.offset + f.size > body_len:
            raise PageError(f"{f.row.where}: ends at {f.offset + f.size}, past body_len {body_len} (Kinds)")
        if f.type != "pad":
            if f.name not in values:
                raise PageError(f"{f.row.where}: a field this test does not know (add it to SPECS)")
            put(buf, 0, f, values[f.name])
    return bytes(buf)


def frame(
    page: Page, kind: str, n: int, seq: int, body: bytes, over: dict | None = None, crc_xor: int = 0
) -> bytes:
    """Header + body + CRC, built from the page's Header, Kinds and Constants alone."""
    h = header_fields(page, len(body))
    kinds = page.table("Kinds").row(kind)
    vals = {
        "magic": page_magic(page),
        "version": page_version(page),
        "kind": int(kinds["code"]),
        "joints": ev(kinds["header joints"], kinds.where, n=n),
        "session": SESSION,
        "body_len": len(body),
        "seq": seq,
        "stamp": STAMP,
        **(over or {}),
    }
    buf = bytearray(h["crc"].offset + h["crc"].size)
    for name, v in vals.items():
        put(buf, 0, h[name], v)
    buf[h["body"].offset : h["body"].offset + len(body)] = body
    put(buf, 0, h["crc"], zlib.crc32(bytes(buf[: h["crc"].offset])) ^ crc_xor)
    return bytes(buf)
