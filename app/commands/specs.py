"""Checkers (:class:`~app.commands.checks.Check`) for the CLI's address-like and named
values: hosts, ``HOST:PORT``, Zenoh endpoints and key chunks, ``--mocap`` sources,
``--rerun`` targets, robots, backends, gaits, time windows, walk profiles, reward
weights. Syntax only, at parse time: nothing is resolved, connected or opened here (the
commands report what fails then, naming the flag).
"""

from __future__ import annotations

import ipaddress
import math
import re
from pathlib import Path

from app.commands.checks import (
    EXISTING_DIR,
    EXISTING_FILE,
    Check,
    CheckError,
    output_file,
)

_LABEL = r"[A-Za-z0-9]([A-Za-z0-9-]{0,61}[A-Za-z0-9])?"
_HOSTNAME = re.compile(rf"{_LABEL}(\.{_LABEL})*\.?")


def host_problem(host: str) -> str | None:
    """Why ``host`` is neither an IP address nor a host name (None: it is one)."""
    try:
        ipaddress.ip_address(host.removeprefix("[").removesuffix("]"))
        return None
    except ValueError:
        pass
    if len(host) <= 253 and _HOSTNAME.fullmatch(host):
        return None
    return f"{host!r}: not an IP address or host name"


def _host(text: str) -> str:
    why = host_problem(text)
    if why is not None:
        raise CheckError(why)
    return text


HOST = Check("a host", _host, ("", "no host", "bad_name!"), "127.0.0.1")


def _split_port(text: str, form: str, free: bool) -> tuple[str, int]:
    host, sep, port = text.rpartition(":")
    lo = 0 if free else 1
    if not sep or not host or not port.isdigit() or not lo <= int(port) <= 65535:
        raise CheckError(f"{{flag}} {form}: cannot read host and port from {text!r} (port {lo} to 65535)")
    why = host_problem(host)
    if why is not None:
        raise CheckError(f"{{flag}} {form}: {why}")
    return host, int(port)


def _host_port(text: str) -> str:
    _split_port(text, "HOST:PORT", free=False)
    return text


HOST_PORT = Check("HOST:PORT", _host_port, ("nohostport", "127.0.0.1:0", "127.0.0.1:65536", ":9"),
                  "127.0.0.1:7002")  # fmt: skip

#: Zenoh's link protocols; those with an address of the form HOST:PORT.
ZENOH_PROTOCOLS = ("tcp", "udp", "tls", "quic", "ws", "unixsock-stream", "unixpipe", "serial", "vsock")
_IP_PROTOCOLS = ("tcp", "udp", "tls", "quic", "ws")


def zenoh_endpoint(listen: bool) -> Check:
    """``PROTOCOL/ADDRESS[?metadata][#config]``; tcp/udp/tls/quic/ws take HOST:PORT (port 0:
    any free one, when listening)."""

    def parse(text: str) -> str:
        proto, sep, rest = text.partition("/")
        address = re.split(r"[?#]", rest, maxsplit=1)[0]
        if not sep or not address:
            raise CheckError(f"{text!r}: a Zenoh endpoint PROTOCOL/ADDRESS, e.g. tcp/127.0.0.1:7447")
        if proto not in ZENOH_PROTOCOLS:
            raise CheckError(f"{text!r}: unknown protocol {proto!r} (one of {', '.join(ZENOH_PROTOCOLS)})")
        if proto in _IP_PROTOCOLS:
            _split_port(address, f"{text!r}: {proto}/HOST:PORT", free=listen)
        return text

    bad = ("bad", "tcp/", "carrier-pigeon/1.2.3.4:5", "tcp/127.0.0.1", "tcp/127.0.0.1:99999")
    return Check("a Zenoh endpoint", parse, (*bad, *(() if listen else ("tcp/127.0.0.1:0",))),
                 "tcp/127.0.0.1:7447")  # fmt: skip


ZENOH_CONNECT = zenoh_endpoint(listen=False)
ZENOH_LISTEN = zenoh_endpoint(listen=True)


def _key_chunk(text: str) -> str:
    if not re.fullmatch(r"[A-Za-z0-9_.\-]+", text):
        raise CheckError(f"{text!r}: one Zenoh key chunk of letters, digits, '_', '.', '-' (lta/<id>/...)")
    return text


ROBOT_ID = Check("a robot id", _key_chunk, ("", "a/b", "b1*", "x y"), "b1_z1")


def _mocap(text: str, virtual: bool) -> str:
    if virtual and text == "virtual":
        return text
    if text.startswith("replay:"):
        path = text[len("replay:") :]
        try:
            EXISTING_FILE(path)
        except CheckError as exc:
            raise CheckError(f"replay:{exc}") from None
        return text
    if text.startswith("axis:"):
        _split_port(text[len("axis:") :], "axis:HOST:PORT", free=False)
        return text
    if text.startswith("axis-udp:"):
        rest = text[len("axis-udp:") :]
        _split_port(rest if ":" in rest else f"127.0.0.1:{rest}", "axis-udp:[HOST:]PORT", free=True)
        return text
    forms = ("virtual | " if virtual else "") + "replay:FILE.bvh | axis:HOST:PORT | axis-udp:[HOST:]PORT"
    raise CheckError(f"{text!r}: expected {forms}")


_MOCAP_BAD = ("replay:/nonexistent/clip.bvh", "axis:localhost", "axis:127.0.0.1:0", "axis-udp:x", "webcam")
MOCAP = Check("a mocap source", lambda t: _mocap(t, virtual=True), _MOCAP_BAD, "virtual")
RECORDED_OR_LIVE_MOCAP = Check("a mocap source", lambda t: _mocap(t, virtual=False),
                               (*_MOCAP_BAD, "virtual"), "axis:127.0.0.1:7001")  # fmt: skip
_RRD = output_file(suffix=".rrd")


def _rerun(text: str) -> str:
    from app.sinks.rerun_target import RerunTargetError, parse_target

    try:
        target = parse_target(text)
    except RerunTargetError as exc:
        raise CheckError(str(exc).replace("--rerun", "{flag}", 1)) from None
    if target.path is not None:
        _RRD(str(target.path))
    return text


RERUN = Check("a Rerun target", _rerun, ("nowhere", "serve=0", "serve=70000", "save=x.txt",
                                         "save=/proc/nope/t.rrd"), "spawn")  # fmt: skip


def _robot(text: str) -> str:
    from robots import registry

    if text not in registry.names():
        raise CheckError(f"{text!r}: no such robot; choose one of {', '.join(registry.names())}")
    return text


ROBOT = Check("a robot", _robot, ("no_such_robot",), "b1_z1")


def _backend(text: str) -> str:
    from app.backends.registry import BACKENDS

    if text not in BACKENDS:  # the message serve has always given
        raise CheckError(f"{text!r}: choose one of {sorted(BACKENDS)}")
    return text


BACKEND = Check("a backend", _backend, ("nope",), "mujoco")


def _gait(text: str) -> str:
    from lta_control.gait.gait_table import Gait

    known = sorted(g.value for g in Gait)
    if text not in known:
        raise CheckError(f"{{flag}}: unknown gait {text!r} (known: {', '.join(known)})")
    return text


GAIT = Check("a gait", _gait, ("gallop",), "trot")


def _window(text: str) -> str:
    a, sep, b = text.partition(":")
    try:
        lo, hi = float(a), float(b)
    except ValueError:
        lo = hi = math.nan
    if not sep or not (math.isfinite(lo) and math.isfinite(hi) and 0.0 <= lo < hi):
        raise CheckError(f"{text!r}: expected A:B in seconds, 0 <= A < B, e.g. 0.5:2.5")
    return text


WINDOW = Check("A:B seconds", _window, ("1", "2:1", "-1:1", "a:b", "0:inf"), "0.5:2.5")


def _profile(text: str) -> str:
    if text.startswith("ramp:"):
        parts = text.split(":")
        try:
            vmax, acc = (float(p) for p in parts[1:]) if len(parts) == 3 else (math.nan, math.nan)
        except ValueError:
            vmax = acc = math.nan
        if not (math.isfinite(vmax) and math.isfinite(acc) and vmax >= 0.0 and acc > 0.0):
            raise CheckError(f"{text!r}: expected ramp:VMAX:ACC (m/s, m/s², VMAX >= 0, ACC > 0)")
        return text
    try:
        EXISTING_FILE(text)
    except CheckError as exc:
        raise CheckError(f"{exc} (a CSV profile t,vx,vy,wz[,gait], or ramp:VMAX:ACC)") from None
    return text


PROFILE = Check("a walk profile", _profile, ("ramp:1", "ramp:0.5:0", "ramp:-1:1", "/nonexistent/p.csv"),
                "ramp:0.5:0.25")  # fmt: skip


def _reward(text: str) -> str:
    from dataclasses import fields

    from lta_control.training.reward import RewardWeights

    known = {f.name: f for f in fields(RewardWeights) if f.type != "bool"}
    name, sep, value = text.partition("=")
    if not sep:
        raise CheckError(f"{text!r}: write NAME=VALUE")
    if name not in known:
        raise CheckError(f"{text!r}: unknown weight {name!r} (known: {', '.join(known)})")
    try:
        v = float(value)
    except ValueError:
        raise CheckError(f"{text!r}: {value!r} is not a number") from None
    try:
        RewardWeights(**{name: v})
    except ValueError as exc:
        raise CheckError(f"{text!r}: {exc}") from None
    return text


REWARD = Check("NAME=VALUE", _reward, ("sigma_z", "w_fly=1", "sigma_p=wide", "sigma_z=0"), "sigma_z=0.05")


def _train_init(text: str) -> str:
    if text in ("bc", "scratch"):
        return text
    try:
        EXISTING_FILE(text)
    except CheckError as exc:
        raise CheckError(f"{exc} (bc | scratch | PATH to a policy .npz)") from None
    return text


TRAIN_INIT = Check("bc | scratch | PATH", _train_init, ("/nonexistent/policy.npz", "warm"), "bc")


def _run_tag(text: str) -> str:
    path, _, _tag = text.partition(":")
    try:
        EXISTING_DIR(path)
    except CheckError as exc:
        raise CheckError(f"{exc} (RUN_DIR[:TAG], a folder of TensorBoard event files)") from None
    return text


RUN_TAG = Check("RUN_DIR[:TAG]", _run_tag, ("/nonexistent/run", "/nonexistent/run:loss/val"),
                str(Path(__file__).parent))  # fmt: skip
