"""The gait scheduler's types: transition methods, its configuration, the velocity command
U_cmd, the planar base state it reads and the GaitReference it writes (thesis §4.2.2)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from enum import StrEnum
from typing import Literal, NamedTuple

import numpy as np

from lta_control.gait.gait_table import (
    GAITS,
    Gait,
    GaitError,
)


class TransitionMethod(StrEnum):
    """How the scheduler moves from one gait's parameters to another's.

    hard: instant switch (0 ticks).
    linear: baseline of thesis §4.3.2: one mean gait period, 1 step per tick, period,
        duty *and* phase offsets linearly interpolated (offsets numerically, not round
        the circle: that is the baseline's known weakness).
    bio: Ch. 4, eqs 4.4-4.8: ``D = ((D_cur + D_new)/2)·C``, ``C = (1 − Ω*/Ω_crit)·C_max``,
        offsets phased the shortest way round (eq 4.8), eq 4.7 jumps ahead when Ω
        leaves the current gait's Froude range.
    arbitrary: Ch. 5, any gait pair: ``C = e^(−2Ω)`` (eq 5.2), n advances by
        ``δ = 1 + Ω_stab/Ω_stab_next`` per tick (eq 5.3).
    """

    hard = "hard"
    linear = "linear"
    bio = "bio"
    arbitrary = "arbitrary"


@dataclass(frozen=True, kw_only=True)
class SchedulerConfig:
    """Timing, geometry and transition settings of the gait scheduler.

    dt: control period, s (thesis: 500 Hz).
    max_leg_length: h of the Froude number Ω = v²/(g h) (eq 4.2), m.
    hip_height: h of Ω_stab = g/(h f²) (§5.2.2), m.
    nominal_base_height: base height above the ground in stance, m; sets the swing apex
        and the capture-point gain k = sqrt(h/g) of the footholds.
    nominal_feet: (4, 2) nominal foot offsets (x, y) from the base, base-yaw frame, m,
        order FL, FR, RL, RR. Stored as a tuple of tuples (hashable, immutable).
    ground_z: height of the (flat) ground, i.e. of the nominal feet, world z, m.
    method: transition method. c_max: C_max of eq 4.6, cycles. froude_crit: Ω_crit of eq 4.6.
    froude_hysteresis: relative band around each Froude boundary for "auto" (0.1 = ±10 %).
    froude_uses_command: Ω uses max(|v_est|, |v_cmd|) (True) or |v_est| only (False).
    froude_filter_s: time constant of the first-order low-pass on |v_est|² used for Ω, s
        (0 = none).
    swing_apex_ratio: swing apex above ground_z as a fraction of nominal_base_height.
    foothold_limits: (x, y, z) clip of footholds around the nominal foot, base-yaw frame, m.
    foothold_feedback: Raibert velocity-feedback gain as a multiple of the capture-point
        gain sqrt(h/g) (1 = the pure capture point; the walker tunes it, see its docstring).
    g: gravity, m/s².
    """

    dt: float = 0.002
    max_leg_length: float
    hip_height: float
    nominal_base_height: float
    nominal_feet: tuple[tuple[float, float], ...]
    ground_z: float = 0.0
    method: TransitionMethod = TransitionMethod.bio
    c_max: float = 2.0
    froude_crit: float = 1.0
    froude_hysteresis: float = 0.1
    froude_uses_command: bool = True
    froude_filter_s: float = 0.0
    swing_apex_ratio: float = 0.25
    foothold_feedback: float = 1.0
    foothold_limits: tuple[float, float, float] = (0.3, 0.2, 0.1)
    g: float = 9.81

    def __post_init__(self) -> None:
        positive = ("dt", "max_leg_length", "hip_height", "nominal_base_height", "c_max", "froude_crit", "g")
        for name in positive:
            value = getattr(self, name)
            if not (isinstance(value, int | float) and math.isfinite(value) and value > 0.0):
                raise GaitError(f"SchedulerConfig.{name} must be a finite number > 0, got {value!r}")
        if not (isinstance(self.ground_z, int | float) and math.isfinite(self.ground_z)):
            raise GaitError(f"SchedulerConfig.ground_z must be a finite number (m), got {self.ground_z!r}")
        if not 0.0 <= self.froude_hysteresis < 0.5:
            raise GaitError(
                f"SchedulerConfig.froude_hysteresis must be in [0, 0.5), got {self.froude_hysteresis!r}"
            )
        if not 0.0 < self.swing_apex_ratio < 1.0:
            raise GaitError(
                f"SchedulerConfig.swing_apex_ratio must be in (0, 1), got {self.swing_apex_ratio!r}"
            )
        try:
            method = TransitionMethod(self.method)
        except ValueError:
            raise GaitError(
                f"SchedulerConfig.method must be one of {[m.value for m in TransitionMethod]}, "
                f"got {self.method!r}"
            ) from None
        object.__setattr__(self, "method", method)
        lim = tuple(float(x) for x in self.foothold_limits)
        if len(lim) != 3 or not all(math.isfinite(x) and x >= 0.0 for x in lim):
            raise GaitError(
                f"SchedulerConfig.foothold_limits must be 3 finite values >= 0 (x, y, z m), "
                f"got {self.foothold_limits!r}"
            )
        object.__setattr__(self, "foothold_limits", lim)
        feet = np.asarray(self.nominal_feet, dtype=float)
        if feet.shape != (4, 2) or not np.all(np.isfinite(feet)):
            raise GaitError(
                f"SchedulerConfig.nominal_feet must be a finite (4, 2) array (FL, FR, RL, RR; x, y m), "
                f"got shape {feet.shape}: {self.nominal_feet!r}"
            )
        object.__setattr__(self, "nominal_feet", tuple((float(x), float(y)) for x, y in feet))
        for gp in GAITS.values():
            if gp.period_s < 2.0 * self.dt:
                raise GaitError(
                    f"SchedulerConfig.dt={self.dt!r} s is too long for {gp.gait} (T={gp.period_s} s)"
                )

    @property
    def swing_apex_m(self) -> float:
        """Swing apex above ground_z, m."""
        return self.swing_apex_ratio * self.nominal_base_height


@dataclass(frozen=True)
class VelocityCommand:
    """U_cmd = [v_x, v_y, ω_z, Γ]: base velocity command and gait request.

    vx, vy: base-yaw frame, m/s. wz: yaw rate, rad/s.
    gait: a :class:`Gait` (strings are converted) or ``"auto"`` (Froude ladder, Ch. 4).
    """

    vx: float = 0.0
    vy: float = 0.0
    wz: float = 0.0
    gait: Gait | Literal["auto"] = "auto"

    def __post_init__(self) -> None:
        for name in ("vx", "vy", "wz"):
            value = getattr(self, name)
            if not (isinstance(value, int | float) and math.isfinite(value)):
                raise GaitError(f"VelocityCommand.{name} must be a finite number, got {value!r}")
        if self.gait != "auto" and not isinstance(self.gait, Gait):
            try:
                object.__setattr__(self, "gait", Gait(self.gait))
            except ValueError:
                raise GaitError(
                    f"VelocityCommand.gait must be 'auto' or one of {[g.value for g in Gait]}, "
                    f"got {self.gait!r}"
                ) from None


@dataclass(frozen=True)
class PlanarBaseState:
    """The base as the gait scheduler sees it: on the ground plane, with its heading
    (the planar part of a :class:`~lta_control.types.BaseState`).

    position_world: (3,) base position, world, m. yaw: heading ψ, rad.
    velocity_world: (3,) base linear velocity, world, m/s. yaw_rate: rad/s (carried for
    completeness; the footholds use the *commanded* yaw rate, as Raibert does).
    Tuples or numpy arrays; tuples of floats are the fastest to read.
    """

    position_world: tuple[float, float, float] | np.ndarray = (0.0, 0.0, 0.0)
    yaw: float = 0.0
    velocity_world: tuple[float, float, float] | np.ndarray = (0.0, 0.0, 0.0)
    yaw_rate: float = 0.0


class TransitionRecord(NamedTuple):
    """One completed transition: gaits and the times (s) of its first and last tick."""

    from_gait: Gait
    to_gait: Gait
    t_start: float
    t_end: float


#: Float layout of the shared output buffer (see :class:`GaitReference`).
_BL, _BG, _PH, _SP, _TH, _VR, _FH, _NF = 0, 16, 26, 30, 34, 38, 50, 62


@dataclass(eq=False)
class GaitReference:
    """The scheduler's output for one tick. One object per scheduler, overwritten in place
    every tick: copy what you want to keep. Arrays are read-only views of two buffers.

    c_ref: (4,) bool reference contact (True = stance). phase: (4,) φ_i in [0, 1).
    swing_progress: (4,) s in [0, 1] of the swing (0 for stance legs).
    p_ref: (4, 3) world foot position references, m. v_ref: (4, 3) their velocities, m/s.
    foothold: (4, 3) world, m: the swing target (Raibert) for swing legs, the held
        touchdown point for stance legs.
    touchdown, liftoff: (4,) bool, True on the tick a leg lands / lifts.
    beta_L: (16,) [c_ref, p_x, p_y, p_z] (§5.2.2). beta_G: (10,) [c_ref, p_z, Ω_stab, κ].
    offsets: (4,) blended phase offsets θ_i.
    kappa: True exactly while a transition is in progress. froude: Ω used by the
        scheduler (eq 4.2). froude_stab: Ω_stab of the blended period.
    gait: current ("from") gait; target_gait: requested gait (== gait when idle).
    blend: w2 of eq 4.4 (1.0 when idle). period_s, duty: blended T (s) and d.
    t_s: time of this tick, s (tick index · dt).
    """

    c_ref: np.ndarray
    phase: np.ndarray
    swing_progress: np.ndarray
    p_ref: np.ndarray
    v_ref: np.ndarray
    foothold: np.ndarray
    touchdown: np.ndarray
    liftoff: np.ndarray
    beta_L: np.ndarray  # noqa: N815 (thesis symbol β_L)
    beta_G: np.ndarray  # noqa: N815 (thesis symbol β_G)
    offsets: np.ndarray
    kappa: bool = False
    froude: float = 0.0
    froude_stab: float = 0.0
    gait: Gait = Gait.stand
    target_gait: Gait = Gait.stand
    blend: float = 1.0
    period_s: float = 0.0
    duty: float = 1.0
    t_s: float = 0.0
    _floats: np.ndarray = field(default=None, repr=False)  # type: ignore[assignment]
    _bools: np.ndarray = field(default=None, repr=False)  # type: ignore[assignment]

    @classmethod
    def allocate(cls) -> GaitReference:
        """Preallocate the buffers and their read-only views."""
        f = np.zeros(_NF)
        b = np.zeros(12, dtype=bool)

        def ro(a: np.ndarray) -> np.ndarray:
            a.flags.writeable = False
            return a

        return cls(
            c_ref=ro(b[0:4]),
            touchdown=ro(b[4:8]),
            liftoff=ro(b[8:12]),
            beta_L=ro(f[_BL:_BG]),
            p_ref=ro(f[_BL + 4 : _BG].reshape(3, 4).T),
            beta_G=ro(f[_BG:_PH]),
            phase=ro(f[_PH:_SP]),
            swing_progress=ro(f[_SP:_TH]),
            offsets=ro(f[_TH:_VR]),
            v_ref=ro(f[_VR:_FH].reshape(4, 3)),
            foothold=ro(f[_FH:_NF].reshape(4, 3)),
            _floats=f,
            _bools=b,
        )
