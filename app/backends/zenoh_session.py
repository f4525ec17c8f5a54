"""Zenoh sessions, key expressions and publisher QoS for the robot link (``docs/wire.md``).

Both ends open their session here: peer mode, multicast and gossip scouting off (the
endpoints are explicit), then a ``--zenoh-config`` file if given, then the endpoint
flags. Keys live under ``lta/<robot_id>/``.
"""

from __future__ import annotations

import getpass
import json
import os
import socket
from dataclasses import dataclass

import zenoh

from app.backends.options import BackendOptions
from lta_control.errors import LtaError


class LinkConfigError(LtaError):
    """A bad ``--zenoh-config`` file or endpoint (the message names it)."""


@dataclass(frozen=True)
class Keys:
    """The link's key expressions for one robot."""

    robot_id: str

    @property
    def state(self) -> str:
        return f"lta/{self.robot_id}/state"

    @property
    def cmd(self) -> str:
        return f"lta/{self.robot_id}/cmd"

    @property
    def mode(self) -> str:
        return f"lta/{self.robot_id}/mode"

    @property
    def info(self) -> str:
        return f"lta/{self.robot_id}/info"

    @property
    def claim(self) -> str:
        return f"lta/{self.robot_id}/claim"

    @property
    def alive_robot(self) -> str:
        return f"lta/{self.robot_id}/alive/robot"

    def alive_console(self, session: int) -> str:
        return f"lta/{self.robot_id}/alive/console/{session:08x}"

    @property
    def alive_consoles(self) -> str:
        return f"lta/{self.robot_id}/alive/console/*"


def default_console_name() -> str:
    try:
        user = getpass.getuser()
    except (KeyError, OSError):
        user = "user"
    return f"{user}@{socket.gethostname()}:{os.getpid()}"


def zenoh_config(opts: BackendOptions) -> zenoh.Config:
    """Peer mode with scouting off, the config file's settings, then the endpoints."""
    if opts.zenoh_config is not None:
        try:
            cfg = zenoh.Config.from_json5(opts.zenoh_config.read_text())
        except (OSError, zenoh.ZError) as exc:
            raise LinkConfigError(f"--zenoh-config {opts.zenoh_config}: {exc}") from exc
    else:
        cfg = zenoh.Config()
        cfg.insert_json5("mode", '"peer"')
        cfg.insert_json5("scouting/multicast/enabled", "false")
        cfg.insert_json5("scouting/gossip/enabled", "false")
    try:
        if opts.listen:
            cfg.insert_json5("listen/endpoints", json.dumps(list(opts.listen)))
        if opts.connect:
            cfg.insert_json5("connect/endpoints", json.dumps(list(opts.connect)))
    except zenoh.ZError as exc:
        raise LinkConfigError(f"endpoints {opts.listen or opts.connect}: {exc}") from exc
    return cfg


def open_session(opts: BackendOptions) -> zenoh.Session:
    try:
        return zenoh.open(zenoh_config(opts))
    except zenoh.ZError as exc:
        where = ", ".join((*opts.listen, *opts.connect)) or "(no endpoint)"
        raise LinkConfigError(f"cannot open a Zenoh session on {where}: {exc}") from exc


def control_publisher(session: zenoh.Session, key: str) -> zenoh.Publisher:
    """Commands and e-stop: express (no batching), real-time priority, dropped under
    congestion rather than queued (a late command is worse than none)."""
    return session.declare_publisher(
        key, express=True, priority=zenoh.Priority.REAL_TIME, congestion_control=zenoh.CongestionControl.DROP
    )


def state_publisher(session: zenoh.Session, key: str) -> zenoh.Publisher:
    """The robot's state: express, one step below the commands, dropped under congestion."""
    return session.declare_publisher(
        key,
        express=True,
        priority=zenoh.Priority.INTERACTIVE_HIGH,
        congestion_control=zenoh.CongestionControl.DROP,
    )
