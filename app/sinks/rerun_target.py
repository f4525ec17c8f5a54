"""Where Rerun telemetry goes: the ``--rerun`` values of the CLI.

``spawn`` (start a native viewer and stream to it), ``serve`` / ``serve=PORT`` (a gRPC
server in this process plus Rerun's web viewer; the URL is printed), ``connect=URL``
(stream to a running viewer or server, ``rerun+http://HOST:PORT/proxy``) and
``save=PATH.rrd`` (write a recording file). Several may be given at once.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Literal

from lta_control.errors import LtaError

#: Rerun's default gRPC port (``rerun`` listens there, ``spawn`` starts a viewer there).
DEFAULT_GRPC_PORT = 9876


class RerunTargetError(LtaError):
    """A ``--rerun`` value that is not one of the accepted forms (message names it)."""


@dataclass(frozen=True)
class RerunTarget:
    """One destination. kind: spawn | serve | connect | save. port: gRPC port (serve);
    url: the viewer/server URL (connect); path: the ``.rrd`` file (save)."""

    kind: Literal["spawn", "serve", "connect", "save"]
    port: int = DEFAULT_GRPC_PORT
    url: str = ""
    path: Path | None = None


def parse_target(text: str) -> RerunTarget:
    """``spawn`` | ``serve[=PORT]`` | ``connect=URL`` | ``save=PATH.rrd`` -> RerunTarget."""
    kind, _, value = text.partition("=")
    if kind == "spawn" and not value:
        return RerunTarget("spawn")
    if kind == "serve":
        if not value:
            return RerunTarget("serve")
        if value.isdigit() and 0 < int(value) < 65536:
            return RerunTarget("serve", port=int(value))
        raise RerunTargetError(f"--rerun {text!r}: serve=PORT needs a port number 1..65535")
    if kind == "connect" and value:
        return RerunTarget("connect", url=value)
    if kind == "save" and value:
        if not value.endswith(".rrd"):
            raise RerunTargetError(f"--rerun {text!r}: save=PATH must name a .rrd file")
        return RerunTarget("save", path=Path(value))
    raise RerunTargetError(f"--rerun {text!r}: expected spawn | serve[=PORT] | connect=URL | save=PATH.rrd")


def parse_targets(texts: list[str] | tuple[str, ...] | None) -> tuple[RerunTarget, ...]:
    """Every ``--rerun`` value given (none: no telemetry)."""
    return tuple(parse_target(t) for t in texts or ())


@dataclass
class RerunConfig:
    """rate_hz: sends per second (10-50). pose_every: ticks between body transforms.
    capacity: rows buffered between two sends (beyond: dropped and counted).
    web_port: the web viewer's port for ``serve`` targets."""

    rate_hz: float = 10.0
    pose_every: int = 10
    capacity: int = 2048
    web_port: int = 9090
    app_id: str = "lta-console"
    start_timeout_s: float = 120.0
