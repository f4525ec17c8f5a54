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

**Update in information form.** R is diagonal and depends only on the contact
pattern, so with A = Hᵀ R⁻¹ H (6×6, per pattern and block) the textbook update
``K = P⁻Hᵀ(HP⁻Hᵀ + R)⁻¹, P = (I − KH)P⁻, x = x⁻ + K(y − Hx⁻)`` is, exactly::

    P = (I + P⁻A)⁻¹ P⁻          x = x⁻ − P g,   g = Hᵀ R⁻¹ (H x⁻ − y)

a 6×6 solve per block instead of a 9×9 one. In numpy the cost is the number of
calls, not flops, so a tick is 6 calls:

* x⁻ and g of every axis in one product on a stacked buffer :attr:`BaseKalmanFilter.Z`
  that holds the inputs *and* the state (``g`` is linear in Z; a fourth, always-zero
  column pads the three world axes to two blocks of two);
* P⁻ and M_k = I + P⁻A_k of both blocks in one product
  ``[1, vec P_k] @ [e_0 | (F⊗F)ᵀ | ((A_kᵀ⊗I)(F⊗F))ᵀ (k = 0, 1) ; Q rows]``
  (column-major vec, as LAPACK reads it);
* one in-place LU solve ``dgesv`` per block, M_k P = P⁻ (called through scipy's Cython
  LAPACK table, ~1 µs; the f2py wrapper is the fallback), written straight into the
  buffer the next tick's product reads (two buffers, alternating);
* one stacked product P g for both blocks and one subtraction for the state.

The per-pattern matrices (16 patterns) are precomputed; a contact change only
switches which one is used.

Units: m, m/s, s. Noise parameters are standard deviations; process noises are
densities (σ² dt per step).
"""

from __future__ import annotations

import ctypes
from dataclasses import dataclass

import numpy as np
from numpy.lib.stride_tricks import as_strided
from scipy.linalg import lapack

from lta_control.errors import LtaError

_N = 6  # per-axis state: p, v, f1..f4
_M = 9  # per-axis measurement rows: v, f_i − p (4), f_i (4, z only)
# rows of the stacked buffer Z (21, 4): columns world axes x, y, z and an always-zero 4th
_Z_ACC = 12  # R·acc (specific force), m/s²
_Z_X = 13  # state rows 13..18: p, v, f1..f4
_Z_H = 19  # (0, 0, ground_z + foot_height)
_Z_G = 20  # (0, 0, −g)
_NZ = 21
# one row per block (k = 0: x and y, 1: z) of the covariance buffers:
#   [1 | vec P_k (36, column-major) | M_0 (36) | M_1 (36)]; block k solves with M_k
_W_P = 1
_W_M = _W_P + _N * _N
_NW = _W_M + 2 * _N * _N


def _cython_lapack(name: str):
    """``name`` from scipy's Cython LAPACK table as a ctypes function of 8 pointers, or None."""
    try:
        from scipy.linalg import cython_lapack

        cap = cython_lapack.__pyx_capi__[name]
        get_name = ctypes.pythonapi.PyCapsule_GetName
        get_name.restype, get_name.argtypes = ctypes.c_char_p, [ctypes.py_object]
        get_ptr = ctypes.pythonapi.PyCapsule_GetPointer
        get_ptr.restype, get_ptr.argtypes = ctypes.c_void_p, [ctypes.py_object, ctypes.c_char_p]
        sig = get_name(cap)
        # dgesv(int *n, int *nrhs, double *a, int *lda, int *ipiv, double *b, int *ldb, int *info)
        if not sig or sig.count(b"int *") != 6 or sig.count(b"*") != 8:
            return None
        ptr = get_ptr(cap, sig)
    except Exception:  # pragma: no cover - depends on the scipy build
        return None
    if not ptr:  # pragma: no cover
        return None
    return ctypes.CFUNCTYPE(None, *([ctypes.c_void_p] * 8))(ptr)


_DGESV = _cython_lapack("dgesv")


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


class KalmanSolveError(LtaError, RuntimeError):
    """The covariance update was singular (corrupted covariance)."""


class BaseKalmanFilter:
    """MIT-Cheetah-style linear KF, run as per-axis 6-state filters (x and y share a covariance).

    Per tick: write the inputs into :attr:`inputs` (or call :meth:`set_inputs`),
    then :meth:`step` with the contact pattern.

    Attributes (world frame; views into the state, valid after :meth:`reset`):
        position: (3,) IMU-point position, m. velocity: (3,) its velocity, m/s.
        feet: (4, 3) foot positions, FOOT_ORDER, m.
        P: (2, 6, 6) covariances: [0] of x and of y, [1] of z (rows p, v, f1..f4). A view
            of the current buffer: the filter alternates between two, so read ``P`` again
            after :meth:`step` (writes to it before a step are used by that step).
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
        # 4th column: a zero "axis" (see the module docstring); inputs and X are (·, 3) views
        self.Z = np.zeros((_NZ, 4))
        self.Z[_Z_H, 2] = c.ground_z + c.foot_height
        self.Z[_Z_G, 2] = -gravity
        self.inputs = self.Z[:13, :3]
        self.X = self.Z[_Z_X : _Z_X + _N, :3]
        self.position = self.X[0]
        self.velocity = self.X[1]
        self.feet = self.X[2:]
        self._build_matrices()
        # [x⁻ (6) ; g of block 0 (6) ; g of block 1 (6)] for the axes x, y, z, 0
        self._XG = xg = np.zeros((3 * _N, 4))
        self._xm = xg[:_N, :3]
        it = xg.itemsize
        # g of each block's own axes: block 0 → (x, y) of rows 6..11, block 1 → (z, 0) of rows 12..17
        self._g = as_strided(xg[_N:], (2, _N, 2), ((_N * 4 + 2) * it, 4 * it, it))
        self._Dbuf = np.zeros((_N, 4))  # P g: rows s, columns x, y, z, 0
        self._D = as_strided(self._Dbuf, (2, _N, 2), (2 * it, 4 * it, it))
        self._Dx = self._Dbuf[:, :3]
        # two covariance buffers (rows: blocks), used alternately as input and output
        self._W = [np.zeros((2, _NW)) for _ in range(2)]
        self._views = []
        for W in self._W:
            W[:, 0] = 1.0
            P = W[:, _W_P:_W_M].reshape(2, _N, _N).transpose(0, 2, 1)  # column-major storage
            self._views.append((W[:, :_W_M], W, P))
        self._cur = 0
        self._PT = np.zeros((2, _N, _N))
        self._solve = self._lapack_calls() if _DGESV is not None else None
        self.reset(np.zeros(3))

    @property
    def P(self) -> np.ndarray:  # noqa: N802 (the conventional name of a covariance)
        return self._views[self._cur][2]

    def _lapack_calls(self) -> list:
        """Prebuilt ctypes arguments of the in-place ``dgesv`` calls, per output buffer and block."""
        self._c_keep = keep = []  # the ctypes objects the pointers point to
        ref = ctypes.addressof
        calls = []
        for W in self._W:
            per = []
            for k in range(2):
                n, info, ipiv = ctypes.c_int(_N), ctypes.c_int(0), (ctypes.c_int * _N)()
                keep += [n, info, ipiv]
                a = W[k, _W_M + k * _N * _N :].ctypes.data  # M_k, column-major 6×6
                b = W[k, _W_P:].ctypes.data  # P⁻ in, P out, column-major 6×6
                ptrs = (ref(n), ref(n), a, ref(n), ref(ipiv), b, ref(n), ref(info))
                per.append((tuple(ctypes.c_void_p(v) for v in ptrs), info))
            calls.append(tuple(per))
        return calls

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
        big = 1e12
        eye = np.eye(_N)
        FF = np.kron(F, F)  # vec(F P Fᵀ) = (F⊗F) vec P (column-major vec, as row-major)
        self._bigs = bigs = np.zeros((16, _W_M, _NW))
        self._FGs = FGs = np.zeros((16, 3 * _N, _NZ))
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
            G = G + GX @ Fz
            b = bigs[pat]  # rows [1, vec P]; columns [1, vec P⁻, vec M_0, vec M_1]
            b[0, 0] = 1.0
            b[1:, _W_P:_W_M] = FF.T
            b[0, _W_P:_W_M] = Q.reshape(-1, order="F")
            FGs[pat, :_N] = Fz
            for k in range(2):
                HtRi = H.T / r[k]  # Hᵀ R⁻¹
                A = HtRi @ H
                AI = np.kron(A.T, eye)  # vec(X A) = (Aᵀ⊗I) vec X (column-major)
                cols = slice(_W_M + k * _N * _N, _W_M + (k + 1) * _N * _N)
                b[1:, cols] = (AI @ FF).T
                b[0, cols] = eye.reshape(-1, order="F") + AI @ Q.reshape(-1, order="F")
                FGs[pat, _N * (1 + k) : _N * (2 + k)] = HtRi @ G
        bigs.setflags(write=False)
        FGs.setflags(write=False)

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
        Z = self.inputs
        Z[_Z_ACC] = specific_force_world
        Z[0:12:3] = y_rel_feet
        Z[1:12:3] = y_vel
        Z[2:12:3] = 0.0 if u_feet is None else u_feet

    def step(self, pat: int) -> None:
        """Predict over dt and correct with :attr:`inputs`, contact pattern ``pat`` (:meth:`pattern`).

        One product gives x⁻ and g; one product gives P⁻ and M_k = I + P⁻A_k of both blocks;
        one LU solve per block gives P = M_k⁻¹ P⁻ in place, one stacked product P g.
        """
        src = self._cur
        dst = 1 - src
        np.matmul(self._FGs[pat], self.Z, self._XG)
        np.matmul(self._views[src][0], self._bigs[pat], self._W[dst])
        solve = self._solve
        if solve is not None:
            (args0, info0), (args1, info1) = solve[dst]
            _DGESV(*args0)
            _DGESV(*args1)
            i0, i1 = info0.value, info1.value
        else:  # f2py wrapper (copies), written back into the in-place layout
            i0, i1 = self._solve_f2py(self._W[dst])
        if i0 or i1:
            raise KalmanSolveError(f"covariance update singular (dgesv {i0}, {i1})")
        self._cur = dst
        np.matmul(self._views[dst][2], self._g, self._D)
        np.subtract(self._xm, self._Dx, self.X)

    @staticmethod
    def _solve_f2py(W: np.ndarray) -> tuple[int, int]:
        infos = []
        for k in range(2):
            n2 = _N * _N
            M = W[k, _W_M + k * n2 : _W_M + (k + 1) * n2].reshape(_N, _N).T  # column-major
            B = W[k, _W_P:_W_M].reshape(_N, _N).T
            _, _, sol, info = lapack.dgesv(M, B)
            if not info:
                B[...] = sol
            infos.append(info)
        return infos[0], infos[1]

    def symmetrise(self) -> None:
        """P ← (P + Pᵀ)/2 (round-off guard; the estimator calls it every 100 ticks)."""
        P = self.P
        np.add(P, P.transpose(0, 2, 1), out=self._PT)
        np.multiply(self._PT, 0.5, out=P)

    def __repr__(self) -> str:
        c = self.config
        return (
            f"BaseKalmanFilter(per-axis 6-state, dt={self.dt} s, σ_acc={c.sigma_acc} m/s²/√Hz, "
            f"σ_kin={c.sigma_kin_pos} m / {c.sigma_kin_vel} m/s, foot height {c.use_foot_height})"
        )
