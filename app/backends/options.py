"""How to reach a backend: the ``--connect`` / ``--listen`` / ``--zenoh-config`` flags."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path


@dataclass(frozen=True)
class BackendOptions:
    """Where a networked backend finds its robot (ignored by the in-process simulation).

    connect / listen: Zenoh endpoint strings (``tcp/127.0.0.1:7447``). zenoh_config: a
    JSON5 Zenoh configuration file for anything else (mode, routers, TLS, credentials);
    the endpoint flags are applied on top of it. view_only: watch the robot, never claim
    control. console: this console's name as the robot reports it to other consoles
    (default: ``user@host:pid``). stale_s: state older than this is a dropped link.
    robot_id: the robot's key prefix ``lta/<robot_id>/`` (default: the robot's name).
    """

    connect: tuple[str, ...] = ()
    listen: tuple[str, ...] = ()
    zenoh_config: Path | None = None
    view_only: bool = False
    console: str | None = None
    stale_s: float = 0.1
    connect_timeout_s: float = 10.0
    robot_id: str | None = None
