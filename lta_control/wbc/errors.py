"""Exceptions of the whole-body controller. One root: :class:`WbcError`."""

from __future__ import annotations

import numpy as np

from lta_control.errors import LtaError


class WbcError(LtaError):
    """Root of every whole-body-controller error."""


class UnknownFrameError(WbcError, KeyError):
    """A task or constraint names a frame the model does not have (message lists them)."""

    def __str__(self) -> str:  # KeyError would repr() the message
        return str(self.args[0])


class InfeasibleQPError(WbcError):
    """The QP had no solution (or returned non-finite values).

    The caller must hold the last safe command (zero joint velocity), never send
    the returned vector. ``exitflag`` is daqp's status code.
    """

    def __init__(self, message: str, exitflag: int, active: list[str]) -> None:
        super().__init__(f"{message} (daqp exitflag {exitflag}; active: {', '.join(active) or 'none'})")
        self.exitflag = exitflag
        self.active = active

    @staticmethod
    def check(x: np.ndarray, exitflag: int, active: list[str]) -> None:
        if exitflag < 1:
            raise InfeasibleQPError("whole-body QP infeasible", exitflag, active)
        if not np.isfinite(x.sum()):  # one reduction: any NaN/inf makes the sum non-finite
            raise InfeasibleQPError("whole-body QP returned non-finite joint velocities", exitflag, active)
