"""Online aggregator of the biomechanics gait metrics, fed once per control tick.

Per tick it evaluates CoT (eq 5.11 and eq 4.3), torque saturation τ% (eq 5.12), the contact
error c_err_avg and the Froude number (eq 4.2); per gait cycle the external work W_ext
(eq 5.13, Cavagna reading, see :mod:`lta_control.metrics.external_work`); per touchdown the
stride durations (:class:`~lta_control.metrics.stride.StrideTimer`).

Two scopes, same keys (:meth:`LocomotionMetrics.summary`):

* ``"window"``: mean over the last ``window_ticks`` ticks (ring buffer). ``w_ext_mean`` is
  the mean over gait cycles that *closed* within those ticks; ``stride_cv`` uses each leg's
  last ``stride_window`` strides. This is the online / reward-shaping figure.
* ``"run"``: mean over every tick (cycle, stride) since construction or :meth:`reset`. This
  is the figure a report gives for a whole run.

Undefined samples (CoT at zero commanded/measured speed) are nan and are left out of both
means; a mean with no defined sample is nan.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Literal

import numpy as np

from lta_control.metrics.cost_of_transport import JOULE_COEFF, V_EPS
from lta_control.metrics.external_work import ExternalWork
from lta_control.metrics.froude import G_EARTH
from lta_control.metrics.stride import StrideTimer
from lta_control.metrics.torque_saturation import check_tau_lim

Scope = Literal["window", "run"]
SUMMARY_KEYS = (
    "cot_mean",
    "cot_ch4_mean",
    "tau_pct_mean",
    "w_ext_mean",
    "c_err_avg_mean",
    "stride_cv",
    "froude_mean",
)
# Columns of the per-tick ring buffer (stride_cv lives in the StrideTimer).
_COT, _COT4, _TAU, _WEXT, _CERR, _FROUDE = range(6)
_COLUMN = {"cot_mean": _COT, "cot_ch4_mean": _COT4, "tau_pct_mean": _TAU}
_COLUMN |= {"w_ext_mean": _WEXT, "c_err_avg_mean": _CERR, "froude_mean": _FROUDE}
_N_COLS = 6
_NAN = math.nan


@dataclass
class LocomotionMetricsConfig:
    """Configuration of :class:`LocomotionMetrics`.

    Attributes:
        mass_kg: total robot mass m, kg.
        tau_lim: joint torque limits τ_lim (n,), N m, in the joint order of ``tau``/``dq``.
        max_leg_length_m: h of the Froude number (eq 4.2), m.
        window_ticks: length of the sliding window, control ticks.
        g: gravitational acceleration, m/s².
        stride_window: strides per leg in the windowed stride CV.
        v_eps: speed at or below which CoT is undefined (nan), m/s.
        min_stride_s: touchdowns closer than this to the leg's previous one are ignored, s.
    """

    mass_kg: float
    tau_lim: np.ndarray
    max_leg_length_m: float
    window_ticks: int = 500
    g: float = G_EARTH
    stride_window: int = 10
    v_eps: float = V_EPS
    min_stride_s: float = 0.0
    n_feet: int = field(default=4, init=False)

    def __post_init__(self) -> None:
        self.tau_lim = check_tau_lim(self.tau_lim)
        if not self.mass_kg > 0.0:
            raise ValueError(f"mass_kg must be positive, got {self.mass_kg!r}")
        if not self.max_leg_length_m > 0.0:
            raise ValueError(f"max_leg_length_m must be positive, got {self.max_leg_length_m!r}")
        if not self.g > 0.0:
            raise ValueError(f"g must be positive in m/s², got {self.g!r}")
        if self.window_ticks < 1:
            raise ValueError(f"window_ticks must be ≥ 1, got {self.window_ticks}")
        if not self.v_eps >= 0.0:
            raise ValueError(f"v_eps must be ≥ 0 m/s, got {self.v_eps!r}")


class LocomotionMetrics:
    """Windowed and whole-run biomechanics metrics; call :meth:`update` once per tick.

    ``update`` uses plain float arithmetic over ``tolist()`` copies of the (n,) joint arrays
    (for n ≈ 18 this is faster than a chain of small numpy calls) and writes into a
    preallocated ring buffer; means are evaluated only when read.
    """

    def __init__(self, config: LocomotionMetricsConfig) -> None:
        self.config = config
        n = config.tau_lim.size
        self.n_joints = n
        self._w_sat = (1.0 / (config.tau_lim * n)).tolist()  # 1 / (n τ_lim,i), 1/(N m)
        self._mg = config.mass_kg * config.g  # N
        self._gh = config.g * config.max_leg_length_m  # m²/s²
        self._eps = config.v_eps
        self._inv_feet = 1.0 / config.n_feet
        self._buf = np.full((config.window_ticks, _N_COLS), _NAN)
        self._mv = memoryview(self._buf.reshape(-1))
        self._w_ext = ExternalWork()
        self._stride = StrideTimer(
            n_legs=config.n_feet, window=config.stride_window, min_stride_s=config.min_stride_s
        )
        self.reset()

    def __repr__(self) -> str:
        cfg = self.config
        return f"LocomotionMetrics(n_joints={self.n_joints}, window={cfg.window_ticks}, ticks={self.ticks})"

    def reset(self) -> None:
        """Empty the window and the whole-run sums."""
        self._buf[:] = _NAN
        self._head = 0  # flat index of the next row in the ring
        self.ticks = 0
        self._run_sum = [0.0] * _N_COLS
        self._run_n = [0] * _N_COLS
        self._cycle_open = False
        self._w_ext.reset()
        self._stride.reset()

    def update(
        self,
        t: float,
        tau: np.ndarray,
        dq: np.ndarray,
        v_cmd: np.ndarray,
        v_base: np.ndarray,
        c_ref: np.ndarray,
        c_meas: np.ndarray,
        e_k: float,
        e_p: float,
        cycle_start: bool,
    ) -> None:
        """Add one control tick.

        Args:
            t: time, s (non-decreasing; stride durations are differences of it).
            tau: measured joint torques (n,), N m.
            dq: measured joint velocities (n,), rad/s.
            v_cmd: base velocity command (3,) = [vx, vy, wz] in m/s, m/s, rad/s. CoT (eq 5.11)
                uses |v_cmd| = hypot(vx, vy); wz (another unit) is excluded, so turning on the
                spot leaves CoT undefined for that tick.
            v_base: base linear velocity (3,), m/s, world frame (state estimate). Its
                horizontal magnitude hypot(vx, vy) is v of the Froude number and of eq 4.3.
            c_ref: reference contact per foot (4,), bool, FOOT_ORDER.
            c_meas: measured contact per foot (4,), bool, FOOT_ORDER.
            e_k: kinetic energy of the body this tick, J (see ``rigid_body_energy``).
            e_p: potential energy of the body this tick, J.
            cycle_start: True on the tick a new gait cycle begins. It closes the previous
                cycle (the step into this tick belongs to it). Work before the first
                ``cycle_start`` is a partial cycle and is discarded.
        """
        # Joint sums: eq 5.11 power, eq 4.3 power, eq 5.12 saturation, one pass.
        p5 = 0.0
        p4 = 0.0
        sat = 0.0
        for a, w, s in zip(tau.tolist(), dq.tolist(), self._w_sat, strict=True):
            p = a * w
            p4 += p
            p += JOULE_COEFF * a * a
            if p > 0.0:
                p5 += p
            sat += (a if a >= 0.0 else -a) * s

        vx_c, vy_c, _ = v_cmd.tolist()
        vx, vy, _ = v_base.tolist()
        v_c = math.sqrt(vx_c * vx_c + vy_c * vy_c)
        v2 = vx * vx + vy * vy
        v = math.sqrt(v2)
        eps = self._eps
        cot5 = p5 / (self._mg * v_c) if v_c > eps else _NAN
        cot4 = p4 / (self._mg * v) if v > eps else _NAN
        froude = v2 / self._gh

        cm = c_meas.tolist()
        mism = 0
        for r, m in zip(c_ref.tolist(), cm, strict=True):
            if r != m:
                mism += 1
        c_err = mism * self._inv_feet
        self._stride.update(t, cm)

        w_ext = _NAN
        ew = self._w_ext
        ew.update(e_k, e_p)
        if cycle_start:
            w = ew.close_cycle()
            if self._cycle_open:
                w_ext = w
            self._cycle_open = True

        # Ring buffer row and whole-run sums (nan = undefined this tick, skipped).
        mv = self._mv
        i = self._head
        rs = self._run_sum
        rn = self._run_n
        mv[i] = cot5
        if cot5 == cot5:
            rs[0] += cot5
            rn[0] += 1
        mv[i + 1] = cot4
        if cot4 == cot4:
            rs[1] += cot4
            rn[1] += 1
        mv[i + 2] = sat
        rs[2] += sat
        mv[i + 3] = w_ext
        if w_ext == w_ext:
            rs[3] += w_ext
            rn[3] += 1
        mv[i + 4] = c_err
        rs[4] += c_err
        mv[i + 5] = froude
        rs[5] += froude
        i += _N_COLS
        self._head = 0 if i == len(mv) else i
        self.ticks += 1

    # --- reading -------------------------------------------------------------------------
    def _window_mean(self, col: int) -> float:
        x = self._buf[:, col]
        ok = ~np.isnan(x)
        k = int(np.count_nonzero(ok))
        return float(x[ok].sum() / k) if k else _NAN

    def _run_mean(self, col: int) -> float:
        n = self.ticks if col in (_TAU, _CERR, _FROUDE) else self._run_n[col]
        return self._run_sum[col] / n if n else _NAN

    def summary(self, scope: Scope = "window") -> dict[str, float]:
        """All metrics as ``{key: value}`` for ``scope`` "window" (default) or "run".

        Keys: ``cot_mean`` (eq 5.11, mean over ticks where it is defined), ``cot_ch4_mean``
        (eq 4.3, idem), ``tau_pct_mean`` (eq 5.12, fraction), ``w_ext_mean`` (J, mean over
        completed gait cycles), ``c_err_avg_mean`` (fraction of feet), ``stride_cv``
        (dimensionless), ``froude_mean`` (dimensionless).
        """
        if scope == "window":
            out = {k: self._window_mean(c) for k, c in _COLUMN.items()}
            out["stride_cv"] = self._stride.cv
        elif scope == "run":
            out = {k: self._run_mean(c) for k, c in _COLUMN.items()}
            out["stride_cv"] = self._stride.cv_run
        else:
            raise ValueError(f"scope must be 'window' or 'run', got {scope!r}")
        return {k: out[k] for k in SUMMARY_KEYS}

    @property
    def cot_mean(self) -> float:
        """Windowed mean CoT of eq 5.11 over defined ticks (dimensionless)."""
        return self._window_mean(_COT)

    @property
    def cot_ch4_mean(self) -> float:
        """Windowed mean CoT of eq 4.3 over defined ticks (dimensionless)."""
        return self._window_mean(_COT4)

    @property
    def tau_pct_mean(self) -> float:
        """Windowed mean torque saturation (fraction)."""
        return self._window_mean(_TAU)

    @property
    def w_ext_mean(self) -> float:
        """Mean W_ext over gait cycles closed within the window, J."""
        return self._window_mean(_WEXT)

    @property
    def c_err_avg_mean(self) -> float:
        """Windowed mean fraction of feet off their reference contact state."""
        return self._window_mean(_CERR)

    @property
    def froude_mean(self) -> float:
        """Windowed mean Froude number (dimensionless)."""
        return self._window_mean(_FROUDE)

    @property
    def stride_cv(self) -> float:
        """Stride CV over each leg's last ``stride_window`` strides (dimensionless)."""
        return self._stride.cv

    @property
    def cycles(self) -> int:
        """Completed gait cycles counted in W_ext (the partial first one excluded)."""
        return max(self._w_ext.cycles - 1, 0)

    @property
    def strides(self) -> int:
        """Strides recorded over all legs."""
        return self._stride.count

    @property
    def last_w_ext_j(self) -> float:
        """W_ext of the most recently completed cycle, J (nan before the first)."""
        return self._w_ext.last_cycle_j if self.cycles else _NAN
