"""The ``[teleop]`` table of a ``--config`` TOML: TeleopConfig fields, checked by name.

``serve --config FILE.toml`` and ``replay --config FILE.toml`` read the same table, so one
file configures both (e.g. ``ts4_gait = "trot"``, ``ts4_locomotion = "lta-m"``). Errors
name the file and the field: an unknown key, a value TeleopConfig refuses, a wrong type.
"""

from __future__ import annotations

import dataclasses
import tomllib
from pathlib import Path

from lta_control.errors import LtaError
from lta_control.teleop.config import TeleopConfig, TeleopConfigError


class TeleopTomlError(LtaError, ValueError):
    """A ``--config`` file's ``[teleop]`` table cannot configure the controller."""


def teleop_config(table: object, source: str) -> TeleopConfig:
    """TeleopConfig from a parsed ``[teleop]`` table (``source``: the file, for messages)."""
    if not isinstance(table, dict):
        raise TeleopTomlError(f"{source}: teleop must be a table, got {type(table).__name__}")
    known = {f.name for f in dataclasses.fields(TeleopConfig)}
    for k in table:
        if k not in known:
            raise TeleopTomlError(f"{source}: unknown key teleop.{k!r}; known: {sorted(known)}")
    try:
        return dataclasses.replace(TeleopConfig(), **table)
    except TeleopConfigError as exc:
        raise TeleopTomlError(f"{source}: teleop.{exc}") from exc


def load_teleop_toml(path: Path) -> TeleopConfig:
    """The ``[teleop]`` table of ``path`` (TeleopConfig defaults without one; the file's
    other keys belong to ``serve`` and are not read here)."""
    try:
        data = tomllib.loads(path.read_text())
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError) as exc:
        raise TeleopTomlError(f"{path}: {exc}") from exc
    return teleop_config(data.get("teleop", {}), str(path))
