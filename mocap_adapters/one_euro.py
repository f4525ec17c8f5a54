"""One-Euro filtering of the operator's hand poses (Casiez, Roussel & Vogel, CHI 2012).

A first-order low-pass whose cutoff rises with speed: ``fc = min_cutoff_hz + beta * |v|``
(``v`` the low-passed rate of change, cutoff ``d_cutoff_hz``), smoothing factor
``a = 1 / (1 + 1 / (2 pi fc dt))``. Slow hands are smoothed hard (tremor, sensor jitter),
fast ones follow with little lag.

Positions (m) are filtered per hand as 3-vectors with ``|v|`` their speed (m/s).
Rotations are filtered on SO(3): the step from the filtered rotation to the new one,
``w = log(R_f^T R)`` (rad), is taken by the fraction ``a``, ``R_f <- R_f exp(a w)``,
with ``|v|`` the low-passed angular speed (rad/s); ``beta`` applies to both, the
rotation's with metres read as radians. Flexion is not filtered (the decoder's
hysteresis and debounce handle it). A frame after a gap longer than ``reset_s``
(or the first) passes unchanged and restarts the filter.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np

from lta_control.types import HandPose, OperatorFrame
from mocap_adapters.so3 import so3_exp, so3_log

__all__ = ["OneEuroConfig", "OneEuroPose", "PoseFilter"]


@dataclass(frozen=True)
class OneEuroConfig:
    """``[mocap]`` filter parameters: ``min_cutoff_hz`` (Hz) and ``beta`` (s/m)."""

    min_cutoff_hz: float = 1.0
    beta: float = 0.5
    d_cutoff_hz: float = 1.0
    reset_s: float = 0.5

    def __post_init__(self) -> None:
        for name in ("min_cutoff_hz", "d_cutoff_hz", "reset_s"):
            if not getattr(self, name) > 0:
                raise ValueError(f"one_euro {name} must be > 0, got {getattr(self, name)}")
        if not self.beta >= 0:
            raise ValueError(f"one_euro beta must be >= 0, got {self.beta}")


def _alpha(cutoff_hz: float, dt: float) -> float:
    return 1.0 / (1.0 + 1.0 / (2.0 * math.pi * cutoff_hz * dt))


@dataclass
class OneEuroPose:
    """One hand's filter state."""

    cfg: OneEuroConfig
    t: float | None = None
    p: np.ndarray = field(default_factory=lambda: np.zeros(3))
    R: np.ndarray = field(default_factory=lambda: np.eye(3))
    speed: float = 0.0
    rate: float = 0.0

    def __call__(self, t: float, pose: HandPose) -> HandPose:
        c = self.cfg
        dt = math.inf if self.t is None else t - self.t
        if dt > c.reset_s:  # the first frame, or after a gap: restart from this pose
            self.t, self.p, self.R = t, pose.position.copy(), pose.rotation.copy()
            self.speed = self.rate = 0.0
        if not 0.0 < dt <= c.reset_s:  # restarted, or a repeated time stamp: the filtered pose
            return HandPose(self.p.copy(), self.R.copy())
        ad = _alpha(c.d_cutoff_hz, dt)
        dp = pose.position - self.p
        self.speed += ad * (float(np.linalg.norm(dp)) / dt - self.speed)
        self.p = self.p + _alpha(c.min_cutoff_hz + c.beta * self.speed, dt) * dp
        w = so3_log(self.R.T @ pose.rotation)
        self.rate += ad * (float(np.linalg.norm(w)) / dt - self.rate)
        a = _alpha(c.min_cutoff_hz + c.beta * self.rate, dt)
        self.R = self.R @ so3_exp(a * w)
        self.t = t
        return HandPose(self.p.copy(), self.R.copy())


class PoseFilter:
    """One-Euro filter of both hands of a stream of operator frames (by their ``t``)."""

    def __init__(self, cfg: OneEuroConfig | None = None) -> None:
        self.cfg = cfg or OneEuroConfig()
        self._hands = {"right": OneEuroPose(self.cfg), "left": OneEuroPose(self.cfg)}

    def __call__(self, frame: OperatorFrame) -> OperatorFrame:
        if not frame.valid:
            return frame
        out = {}
        for side, f in self._hands.items():
            h = getattr(frame, f"{side}_hand")
            out[f"{side}_hand"] = None if h is None else f(frame.t, h)
        return replace(frame, **out)
