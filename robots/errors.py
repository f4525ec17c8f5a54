"""Exceptions raised while locating, processing or looking up robot models."""

from __future__ import annotations

from lta_control.errors import LtaError


class RobotDataError(LtaError):
    """A robot model cannot be built: missing package data or a malformed/unsupported URDF."""


class UnknownRobotError(RobotDataError, KeyError):
    """``registry.get`` was given a name that is not registered; the message lists the valid names."""

    def __str__(self) -> str:  # KeyError would repr() the message and add quotes
        return str(self.args[0]) if self.args else ""
