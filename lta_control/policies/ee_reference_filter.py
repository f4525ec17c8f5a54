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
        """One predict + correct with measurement ``z`` (3,); returns p_filt (a view: copy to keep).

        The 2x2 covariance algebra is written out in floats (``P`` is kept symmetric as
        the matrix form keeps it): at batch 1 numpy's per-call cost was most of the tick's
        filter time (11 µs against 3 µs).
        """
        if not self._started:
            self.reset(z)
            return self.p
        c = self.config
        dt = c.dt
        self.p += dt * self.v
        (p00, p01), (p10, p11) = self.P.tolist()
        (q00, q01), (q10, q11) = self.Q.tolist()
        # P = F P Fᵀ + Q with F = [[1, dt], [0, 1]]
        a00, a01 = p00 + dt * p10, p01 + dt * p11
        n00 = a00 + dt * a01 + q00
        n01 = a01 + q01
        n10 = p10 + dt * p11 + q10
        n11 = p11 + q11
        S = n00 + c.r
        k0, k1 = n00 / S, n10 / S
        innov = np.subtract(z, self.p)
        self.p += k0 * innov
        self.v += k1 * innov
        # P - K P[0, :]
        self.P = np.array([[n00 - k0 * n00, n01 - k0 * n01], [n10 - k1 * n00, n11 - k1 * n01]])
        return self.p
