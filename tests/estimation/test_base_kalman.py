"""The state estimator's Kalman filter (thesis §4.2.1): the batched per-axis filter equals the
18-state filter written plainly (state [p, v, f1..f4], world frame, m, m/s), step by step.
"""

from __future__ import annotations

import numpy as np
from estimation_recordings import DT

from lta_control.estimation.base_kalman import BaseKalmanFilter, KalmanConfig

# -- Kalman filter -----------------------------------------------------------------------------


class TextbookKF:
    """The 18-state filter written plainly (state [p, v, f1..f4], world), as a reference."""

    def __init__(self, c: KalmanConfig, dt: float, g: float) -> None:
        self.c, self.dt, self.g = c, dt, g
        self.x = np.zeros(18)
        self.P = np.zeros((18, 18))

    def step(self, sf_world, y_rel, y_vel, u, contact) -> None:
        c, dt = self.c, self.dt
        a = sf_world + np.array([0.0, 0.0, -self.g])
        F = np.eye(18)
        F[0:3, 3:6] = dt * np.eye(3)
        self.x = F @ self.x
        self.x[0:3] += 0.5 * dt * dt * a
        self.x[3:6] += dt * a
        q = [c.sigma_pos**2] * 3 + [c.sigma_acc**2] * 3
        for s in contact:
            q += [(c.sigma_foot_stance if s else c.sigma_foot_swing) ** 2] * 3
        for i in range(4):
            self.x[6 + 3 * i : 9 + 3 * i] += dt * u[i]
        self.P = F @ self.P @ F.T + np.diag(q) * dt
        H, y, r = [], [], []
        for i in range(4):
            for k in range(3):
                h = np.zeros(18)
                h[6 + 3 * i + k], h[k] = 1.0, -1.0
                H.append(h), y.append(y_rel[i, k]), r.append(c.sigma_kin_pos**2)
            if contact[i]:
                for k in range(3):
                    h = np.zeros(18)
                    h[3 + k] = 1.0
                    H.append(h), y.append(y_vel[i, k]), r.append(c.sigma_kin_vel**2)
                if c.use_foot_height:
                    h = np.zeros(18)
                    h[6 + 3 * i + 2] = 1.0
                    H.append(h), y.append(c.ground_z + c.foot_height), r.append(c.sigma_height**2)
        H, y = np.array(H), np.array(y)
        S = H @ self.P @ H.T + np.diag(r)
        K = self.P @ H.T @ np.linalg.inv(S)
        self.x = self.x + K @ (y - H @ self.x)
        self.P = (np.eye(18) - K @ H) @ self.P


def test_batched_per_axis_kalman_equals_the_textbook_18_state_filter():
    c = KalmanConfig(foot_height=0.04)
    kf = BaseKalmanFilter(c, DT, 9.81)
    ref = TextbookKF(c, DT, 9.81)
    rng = np.random.default_rng(11)
    p0 = np.array([0.1, -0.2, 0.5])
    feet0 = p0 + rng.normal(0.0, 0.3, (4, 3))
    kf.reset(p0, np.array([0.1, 0.0, -0.05]), feet0)
    ref.x[0:3], ref.x[3:6], ref.x[6:] = p0, [0.1, 0.0, -0.05], feet0.reshape(12)
    ref.P = np.zeros((18, 18))
    for b in range(2):  # same initial covariance, expanded to 18 states
        for k in [0, 1] if b == 0 else [2]:
            idx = [k, 3 + k] + [6 + 3 * i + k for i in range(4)]
            ref.P[np.ix_(idx, idx)] = kf.P[b]
    patterns = [15, 15, 14, 13, 0, 11, 7, 15, 5, 10, 15]
    for step in range(330):
        contact = [(patterns[step // 30] >> i) & 1 == 1 for i in range(4)]
        sf = np.array([0.0, 0.0, 9.81]) + rng.normal(0.0, 0.5, 3)
        y_rel = feet0 - p0 + rng.normal(0.0, 0.01, (4, 3))
        y_vel = rng.normal(0.0, 0.05, (4, 3))
        u = rng.normal(0.0, 0.01, (4, 3))
        kf.set_inputs(sf, y_rel, y_vel, u)
        kf.step(kf.pattern(contact))
        ref.step(sf, y_rel, y_vel, u, contact)
        x = np.concatenate([kf.position, kf.velocity, kf.feet.reshape(12)])
        assert np.abs(x - ref.x).max() < 1e-9, step
    for k in range(3):
        idx = [k, 3 + k] + [6 + 3 * i + k for i in range(4)]
        assert np.abs(kf.P[0 if k < 2 else 1] - ref.P[np.ix_(idx, idx)]).max() < 1e-12
    # the axes are uncoupled in the reference too
    assert np.abs(ref.P[0, [1, 2, 4, 5]]).max() < 1e-15
