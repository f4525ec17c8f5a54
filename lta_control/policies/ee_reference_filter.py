"""The Kalman filter of §6.2.1 that smooths ``Δp_ref + p_cmd`` into ``p_filt^ref``.

Per axis a constant-velocity model ``x = [p, ṗ]``: ``x' = F x + w`` with white-
acceleration process noise of spectral density ``q`` (m²/s³), measurement ``z = p + v``,
``v ~ N(0, r)`` (m²). The thesis cites a standard implementation without its noise
values; ``q`` and ``r`` here set a bandwidth of a few Hz at 500 Hz (measured step
response in the tests: 90 % in ~0.2 s). The three axes share F, Q, R, so their
covariances are equal and one 2x2 covariance serves all three.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class ReferenceFilterConfig:
    dt: float = 0.002
    q: float = 20.0  # m²/s³, white-acceleration density
    r: float = 1e-3  # m², measurement variance


class EeReferenceFilter:
    """Constant-velocity Kalman filter on a 3-D position reference (any fixed frame)."""

    def __init__(self, config: ReferenceFilterConfig | None = None) -> None:
        self.config = c = config or ReferenceFilterConfig()
        dt = c.dt
        self.F = np.array([[1.0, dt], [0.0, 1.0]])
        self.Q = c.q * np.array([[dt**3 / 3.0, dt**2 / 2.0], [dt**2 / 2.0, dt]])
        self.p = np.zeros(3)
        self.v = np.zeros(3)
        self.P = np.eye(2)
        self._started = False

    def reset(self, p: np.ndarray) -> None:
        self.p = np.asarray(p, dtype=float).copy()
        self.v = np.zeros(3)
        self.P = np.diag([self.config.r, 1.0])
        self._started = True

    def update(self, z: np.ndarray) -> np.ndarray:
        """One predict + correct with measurement ``z`` (3,); returns p_filt (a view: copy to keep)."""
        if not self._started:
            self.reset(z)
            return self.p
        dt = self.config.dt
        self.p += dt * self.v
        P = self.F @ self.P @ self.F.T + self.Q
        S = P[0, 0] + self.config.r
        k0, k1 = P[0, 0] / S, P[1, 0] / S
        innov = np.asarray(z, dtype=float) - self.p
        self.p += k0 * innov
        self.v += k1 * innov
        K = np.array([[k0], [k1]])
        self.P = P - K @ P[:1, :]
        return self.p
