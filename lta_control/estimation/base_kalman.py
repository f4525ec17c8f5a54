"""Linear Kalman filter for base position and velocity from IMU acceleration and leg kinematics.

Thesis §4.2.1 (after Bledt et al., MIT Cheetah 3, IROS 2018): with the
orientation R known from the orientation filter the model is linear. State in
the world frame: the IMU point's position ``p`` and velocity ``v`` and the
four foot positions ``f_i`` (FOOT_ORDER)::

    process    p ← p + v dt + ½ a dt²,   v ← v + a dt,   f_i ← f_i + u_i dt
               a = R·acc + g   (world acceleration of the IMU point, m/s²)
               u_i = rolling velocity of a stance sphere foot (0 if not modelled)
    measure    f_i − p = y_i = R (r_i − r_imu)                 kinematics, m
               v       = ẏ_i = u_i − R (J_i q̇ + ω × (r_i − r_imu))   stance feet, m/s
               f_i,z   = ground_z + foot_height                 stance feet only

Swing feet: their position states get a huge process noise, so the kinematic
measurement re-anchors them every tick and tells nothing about the base; their
velocity and height measurements are dropped (weight 0 / huge variance). A
stance foot is a fixed point with a small random walk (slip).

**Why per axis, and why x and y share one covariance.** With R known, F, H and
the (isotropic) noises act on x, y and z identically and independently: the
18-state filter is exactly three 6-state filters [p, v, f_1..f_4], one per
world axis. x and y see the same measurements and noise, so their covariances
(and gains) are equal: one recursion serves both; z differs only by the
foot-height rows (x/y carry them with a 1e12 m² variance, i.e. no information,
so one H serves all axes). Covariances are therefore a (2, 6, 6) batch with 9
measurement rows each; the four per-foot velocity rows are replaced by their
inverse-variance-weighted mean (exactly equivalent for independent noises).
In numpy the cost is the number of calls, not flops, so a tick is ~12 array
calls and two 9×9 LAPACK Cholesky solves (``dposv``); an 18-state filter needs a
28×28 solve and as many calls, three separate per-axis filters three solves:

* P⁻, P⁻Hᵀ and S = HP⁻Hᵀ + R of both blocks in one BLAS product
  ``[vec P_k, e_k] @ [(F⊗F)ᵀ | (F⊗HF)ᵀ | (HF⊗HF)ᵀ ; Q and R rows]``;
* x⁻ and the innovation in one product on a stacked buffer :attr:`BaseKalmanFilter.Z`
  that holds the inputs *and* the state;
* one Cholesky solve per block gives Kᵀ and S⁻¹·innovation together, and one
  product per block gives K H P⁻ and the state correction together.

Pattern-dependent rows (Q, R, velocity weights) are precomputed for the 16
contact patterns and swapped in only when the contact changes.

Units: m, m/s, s. Noise parameters are standard deviations; process noises are
densities (σ² dt per step).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.linalg import lapack

_N = 6  # per-axis state: p, v, f1..f4
_M = 9  # per-axis measurement rows: v, f_i − p (4), f_i (4, z only)
# rows of the stacked buffer Z (n, 3), world axes
_Z_ACC = 12  # R·acc (specific force), m/s²
_Z_X = 13  # state rows 13..18: p, v, f1..f4
_Z_H = 19  # (0, 0, ground_z + foot_height)
_Z_G = 20  # (0, 0, −g)
_NZ = 21
# offsets in the per-block covariance product
_O_PHT = 36  # P⁻Hᵀ, 6×9
_O_E = _O_PHT + _N * _M  # (H x⁻ − y)ᵀ slot, 2×9 (filled after the product)
_O_S = _O_E + 2 * _M  # S, 9×9


@dataclass(frozen=True)
class KalmanConfig:
    """Noise model of :class:`BaseKalmanFilter`.

    sigma_acc: accelerometer / model error, (m/s²)/√Hz (process noise of v).
    sigma_pos: process noise of p, m/√s (integration slack).
    sigma_foot_stance: random walk of a stance foot (slip), m/√s.
    sigma_foot_swing: random walk of a swing foot, m/√s (large: the foot is free).
    sigma_kin_pos: foot position relative to the IMU from kinematics, m.
    sigma_kin_vel: foot-velocity-implied base velocity, per foot, m/s.
    sigma_height: stance foot height above the ground, m.
    use_foot_height: measure stance-foot height against ``ground_z`` (flat ground).
    ground_z: ground height, m. foot_height: foot-frame height above the ground in stance, m
        (the sphere radius when the foot frame is the sphere centre).
    init_sigma_pos, init_sigma_vel, init_sigma_foot: initial standard deviations, m, m/s, m.
    """

    sigma_acc: float = 0.5
    sigma_pos: float = 0.001
    sigma_foot_stance: float = 0.005
    sigma_foot_swing: float = 10.0
    sigma_kin_pos: float = 0.005
    sigma_kin_vel: float = 0.3
    sigma_height: float = 0.005
    use_foot_height: bool = True
    ground_z: float = 0.0
    foot_height: float = 0.0
    init_sigma_pos: float = 0.001
    init_sigma_vel: float = 0.05
    init_sigma_foot: float = 1.0

    def __post_init__(self) -> None:
        for name in (
            "sigma_acc",
            "sigma_pos",
            "sigma_foot_stance",
            "sigma_foot_swing",
            "sigma_kin_pos",
            "sigma_kin_vel",
            "sigma_height",
            "init_sigma_pos",
            "init_sigma_vel",
            "init_sigma_foot",
        ):
            v = getattr(self, name)
            if not (v > 0.0 and np.isfinite(v)):
                raise ValueError(f"KalmanConfig.{name} must be finite and > 0, got {v}")


class KalmanSolveError(RuntimeError):
    """The innovation covariance was not positive definite (corrupted covariance)."""


class BaseKalmanFilter:
    """MIT-Cheetah-style linear KF, run as per-axis 6-state filters (x and y share a covariance).

    Per tick: write the inputs into :attr:`inputs` (or call :meth:`set_inputs`),
    then :meth:`step` with the contact pattern.

    Attributes (world frame; views into the state, valid after :meth:`reset`):
        position: (3,) IMU-point position, m. velocity: (3,) its velocity, m/s.
        feet: (4, 3) foot positions, FOOT_ORDER, m.
        P: (2, 6, 6) covariances: [0] of x and of y, [1] of z (rows p, v, f1..f4).
        inputs: (13, 3) per-tick inputs, world axes: row 3i ``y_i = f_i − p`` (m),
            3i+1 the IMU velocity implied by foot i (m/s), 3i+2 its rolling velocity
            ``u_i`` (m/s), row 12 ``R·acc`` (specific force, m/s²).
    """

    def __init__(self, config: KalmanConfig, dt: float, gravity: float = 9.81) -> None:
        if not dt > 0.0:
            raise ValueError(f"dt must be > 0, got {dt}")
        self.config = c = config
        self.dt = dt
        self.gravity = gravity
        self.Z = np.zeros((_NZ, 3))
        self.Z[_Z_H, 2] = c.ground_z + c.foot_height
        self.Z[_Z_G, 2] = -gravity
        self.inputs = self.Z[:13]
        self.X = self.Z[_Z_X : _Z_X + _N]
        self.position = self.X[0]
        self.velocity = self.X[1]
        self.feet = self.X[2:]
        self._P_aug = np.zeros((2, 38))  # [vec P_k, block indicator (2)]
        self._P_aug[0, 36] = self._P_aug[1, 37] = 1.0
        self.P = self._P_aug[:, :36].reshape(2, _N, _N)  # view
        self._build_matrices()
        # work arrays
        self._XE = np.zeros((_N + _M, 3))  # [x⁻ ; H x⁻ − y]
        # per block [vec P⁻ (36) | P⁻Hᵀ (6×9) | (H x⁻ − y)ᵀ slot (2×9) | S (9×9)]
        self._OUT = np.zeros((2, _O_S + _M * _M))
        o = self._OUT
        self._Pm = o[:, :36].reshape(2, _N, _N)
        self._PHt = o[:, _O_PHT:_O_E].reshape(2, _N, _M)
        self._Bt = [o[k, _O_PHT:_O_S].reshape(_N + 2, _M) for k in range(2)]  # C (8, 9) = F (9, 8)
        self._Ext = o[0, _O_E:_O_S].reshape(2, _M)
        self._Ez = o[1, _O_E : _O_E + _M]
        self._Sk = [o[k, _O_S:].reshape(_M, _M) for k in range(2)]
        self._KPX = np.zeros((2, _N, _N + 2))
        self._PT = np.zeros((2, _N, _N))
        self._pat = -1
        self.reset(np.zeros(3))

    def _build_matrices(self) -> None:
        c, dt = self.config, self.dt
        F = np.eye(_N)
        F[0, 1] = dt
        # one H for every axis; the x/y "height" rows get a variance of 1e12 (no information)
        H = np.zeros((_M, _N))
        H[0, 1] = 1.0  # v
        for i in range(4):
            H[1 + i, 0] = -1.0  # f_i − p
            H[1 + i, 2 + i] = 1.0
        H[5:9, 2:6] = np.eye(4)  # f_i,z
        # state prediction from Z: X⁻ = Fz Z
        Fz = np.zeros((_N, _NZ))
        Fz[:, _Z_X : _Z_X + _N] = F
        Fz[0, _Z_ACC] = Fz[0, _Z_G] = 0.5 * dt * dt
        Fz[1, _Z_ACC] = Fz[1, _Z_G] = dt
        for i in range(4):
            Fz[2 + i, 3 * i + 2] = dt  # rolling
        self._Fz = Fz
        big = 1e12
        HF = H @ F
        # rows of the per-tick product [vec P_k, e_k] @ big, blocks k = 0 (x, y), 1 (z)
        n_out = _O_S + _M * _M
        self._big = np.zeros((38, n_out))
        self._big[:36, :36] = np.kron(F, F).T  # vec(F P Fᵀ) = (F⊗F) vec P (row-major vec)
        self._big[:36, _O_PHT:_O_E] = np.kron(F, HF).T  # vec(F P Fᵀ Hᵀ)
        self._big[:36, _O_S:] = np.kron(HF, HF).T  # vec(H F P Fᵀ Hᵀ)
        # per pattern and block: Q and R, which enter only through the indicator rows 36, 37
        self._big_rows = np.zeros((16, 2, n_out))
        self._G = np.zeros((16, _M, _NZ))
        for pat in range(16):
            st = [(pat >> i) & 1 == 1 for i in range(4)]
            Q = np.diag(
                [c.sigma_pos**2 * dt, c.sigma_acc**2 * dt]
                + [(c.sigma_foot_stance if s else c.sigma_foot_swing) ** 2 * dt for s in st]
            )
            r = np.full((2, _M), big)
            n = sum(st)
            if n:
                r[:, 0] = c.sigma_kin_vel**2 / n  # variance of the mean of n feet
            r[:, 1:5] = c.sigma_kin_pos**2
            if c.use_foot_height:
                r[1, 5:9] = [c.sigma_height**2 if s else big for s in st]
            for k in range(2):
                row = self._big_rows[pat, k]
                row[:36] = Q.reshape(36)
                row[_O_PHT:_O_E] = (Q @ H.T).reshape(_N * _M)
                row[_O_S:] = (H @ Q @ H.T + np.diag(r[k])).reshape(_M * _M)
            # G Z⁻ = H x⁻ − y (Z⁻: Z with the predicted state)
            G = np.zeros((_M, _NZ))
            G[0, _Z_X + 1] = 1.0
            for i in range(4):
                if n:
                    G[0, 3 * i + 1] = -(1.0 / n if st[i] else 0.0)
                G[1 + i, _Z_X + 2 + i] = 1.0
                G[1 + i, _Z_X] = -1.0
                G[1 + i, 3 * i] = -1.0
                G[5 + i, _Z_X + 2 + i] = 1.0
                G[5 + i, _Z_H] = -1.0
            # the same from the *current* Z: replace the state columns by the prediction
            GX = G[:, _Z_X : _Z_X + _N].copy()
            G[:, _Z_X : _Z_X + _N] = 0.0
            self._G[pat] = G + GX @ Fz
        # [Fz; G'] @ Z = [x⁻ ; H x⁻ − y]; pattern-dependent rows refreshed on contact changes
        self._FG = np.zeros((_N + _M, _NZ))
        self._FG[:_N] = Fz
        for a in (self._Fz, self._big_rows, self._G):
            a.setflags(write=False)

    def reset(self, p_world: np.ndarray, v_world: np.ndarray | None = None, feet_world=None) -> None:
        """Start at IMU position ``p_world`` (m) and velocity ``v_world`` (m/s, default 0).

        ``feet_world``: (4, 3) foot positions, m, or None (unknown: large initial variance).
        """
        c = self.config
        self.X[0] = p_world
        self.X[1] = 0.0 if v_world is None else v_world
        unknown = feet_world is None
        self.X[2:] = np.asarray(p_world) if unknown else feet_world
        sf = c.init_sigma_foot if unknown else c.sigma_kin_pos
        self.P[:] = np.diag([c.init_sigma_pos**2, c.init_sigma_vel**2] + [sf**2] * 4)

    @staticmethod
    def pattern(contact) -> int:
        """Contact pattern index: bit i set when foot i (FOOT_ORDER) is in stance."""
        a, b, c, d = contact.tolist() if isinstance(contact, np.ndarray) else contact
        return (1 if a else 0) | (2 if b else 0) | (4 if c else 0) | (8 if d else 0)

    def set_inputs(
        self,
        specific_force_world: np.ndarray,
        y_rel_feet: np.ndarray,
        y_vel: np.ndarray,
        u_feet: np.ndarray | None = None,
    ) -> None:
        """Fill :attr:`inputs` (world axes).

        ``R·acc`` (3,), m/s²; ``f_i − p`` (4, 3), m; IMU velocities implied by the feet (4, 3)
        and foot rolling velocities (4, 3, default 0), m/s.
        """
        Z = self.Z
        Z[_Z_ACC] = specific_force_world
        Z[0:12:3] = y_rel_feet
        Z[1:12:3] = y_vel
        Z[2:12:3] = 0.0 if u_feet is None else u_feet

    def step(self, pat: int) -> None:
        """Predict over dt and correct with :attr:`inputs`, contact pattern ``pat`` (:meth:`pattern`).

        One product gives x⁻ and the (negated) innovation H x⁻ − y; one product gives
        P⁻, P⁻Hᵀ and S = H P⁻ Hᵀ + R of both blocks; one Cholesky solve per block gives
        [Kᵀ | S⁻¹(Hx⁻ − y)], and one product per block P⁻Hᵀ [Kᵀ | …] = [K H P⁻ | K(Hx⁻ − y)].
        """
        if pat != self._pat:  # contact change: pattern-dependent columns
            self._pat = pat
            self._big[36:] = self._big_rows[pat]
            self._FG[_N:] = self._G[pat]
        XE, OUT, KPX = self._XE, self._OUT, self._KPX
        np.matmul(self._FG, self.Z, out=XE)
        np.matmul(self._P_aug, self._big, out=OUT)
        self._Ext[:] = XE[_N:, :2].T
        self._Ez[:] = XE[_N:, 2]
        Bt0, Bt1 = self._Bt
        _, sol0, info0 = lapack.dposv(self._Sk[0], Bt0.T)
        _, sol1, info1 = lapack.dposv(self._Sk[1], Bt1.T)
        if info0 or info1:
            raise KalmanSolveError(f"innovation covariance not positive definite (dposv {info0}, {info1})")
        PHt = self._PHt
        np.matmul(PHt[0], sol0, out=KPX[0])
        np.matmul(PHt[1], sol1, out=KPX[1])
        np.subtract(self._Pm, KPX[:, :, :_N], out=self.P)
        X = self.X
        np.subtract(XE[:_N, :2], KPX[0, :, _N:], out=X[:, :2])
        np.subtract(XE[:_N, 2], KPX[1, :, _N], out=X[:, 2])

    def symmetrise(self) -> None:
        """P ← (P + Pᵀ)/2 (round-off guard; the estimator calls it every 100 ticks)."""
        np.add(self.P, self.P.transpose(0, 2, 1), out=self._PT)
        np.multiply(self._PT, 0.5, out=self.P)

    def __repr__(self) -> str:
        c = self.config
        return (
            f"BaseKalmanFilter(per-axis 6-state, dt={self.dt} s, σ_acc={c.sigma_acc} m/s²/√Hz, "
            f"σ_kin={c.sigma_kin_pos} m / {c.sigma_kin_vel} m/s, foot height {c.use_foot_height})"
        )
