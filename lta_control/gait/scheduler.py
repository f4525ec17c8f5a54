"""Bio-inspired gait scheduler (BGS, thesis Ch. 4 §4.2.2 and Ch. 5 §5.2.2): contacts, swing
references and gait transitions, one :meth:`GaitScheduler.update` per control tick.

Pure planning: no I/O, no solver. Every tick the scheduler takes the command
``U_cmd = [v_x, v_y, ω_z, Γ]`` (:class:`VelocityCommand`) and the estimated base
state (:class:`PlanarBaseState`) and overwrites one preallocated :class:`GaitReference`
in place. Frames: world (z up) unless a name says base-yaw frame (the world frame
rotated by the base heading ψ about z). Units: m, s, rad. Leg order is
``robots.description.FOOT_ORDER`` = (FL, FR, RL, RR).

Phase (eq 4.1): leg 1's phase φ_1 advances by dt/T per tick (T the blended period),
``φ_i = (φ_1 + θ_i) mod 1``; a leg is in stance while ``φ_i < d`` and swings for
``φ_i ≥ d`` (stance first, as in the thesis). Stand (d = 1) never swings.

Transitions (:class:`TransitionMethod`, laid out by :mod:`lta_control.gait.transitions`) blend
period and duty with ``w1 = 1 − n/D, w2 = n/D`` (eq 4.4) over ``D`` ticks and move the phase
offsets by eq 4.8. A transition counts ticks from the tick its request is taken (n = 0, the
output still equals the "from" parameters) to the tick the blend reaches w2 = 1
(output equals the new row); ``kappa`` is True on exactly those ticks, so a hard
switch shows ``kappa`` on one tick and lasts 0 ticks.

Swing (Ch. 5): x/y follow a minimum-jerk profile from the lift-off point to the
Raibert foothold (recomputed every tick, :mod:`lta_control.gait.footholds`); z adds
``apex · 64 s³(1−s)³`` (peak ``apex`` at s = ½, zero vertical velocity *and*
acceleration at lift-off and touchdown, smoother than the sin(πs) bump of
:mod:`static_crawl`). Stance feet hold their touchdown point.
"""

from __future__ import annotations

import math

import numpy as np

from lta_control.gait.footholds import raibert_foothold
from lta_control.gait.gait_table import GAITS, Gait, GaitError, select_froude_gait
from lta_control.gait.scheduler_types import (  # re-exported: the scheduler's public types
    _NF,
    GaitReference,
    PlanarBaseState,
    SchedulerConfig,
    TransitionMethod,
    TransitionRecord,
    VelocityCommand,
)
from lta_control.gait.transitions import Eq47Bounds, plan_transition


def _wrap(x: float) -> float:
    x %= 1.0
    return 0.0 if x >= 1.0 else x  # -1e-18 % 1.0 == 1.0 in floating point


class GaitScheduler:
    """Phase-based gait generator with gait transitions (BGS).

    Args:
        config: :class:`SchedulerConfig`.
        feet_world: (4, 3) initial foot positions, world, m (FL, FR, RL, RR); all four
            feet are taken to be in contact at start.
        gait: initial gait.

    A request for a gait other than the current target starts a transition on that
    tick. If one is already running it is abandoned (not logged) and the new one starts
    from the *blended* parameters of the previous tick, so period, duty and offsets stay
    continuous; its "from" label is whichever gait had the larger weight.
    With ``gait="auto"`` a new rung is only chosen when no transition is running (while
    one runs, eq 4.7 speeds it up instead of stacking another, as in the thesis).
    """

    def __init__(self, config: SchedulerConfig, feet_world: np.ndarray, gait: Gait = Gait.stand) -> None:
        feet = np.asarray(feet_world, dtype=float)
        if feet.shape != (4, 3) or not np.all(np.isfinite(feet)):
            raise GaitError(
                f"feet_world must be a finite (4, 3) array (FL, FR, RL, RR), got shape {feet.shape}"
            )
        try:
            gait = Gait(gait)
        except ValueError:
            raise GaitError(f"gait must be one of {[g.value for g in Gait]}, got {gait!r}") from None
        cfg = config
        self.config = cfg
        self.transitions: list[TransitionRecord] = []
        self._dt = cfg.dt
        self._inv_gh = 1.0 / (cfg.g * cfg.max_leg_length)
        self._v2_lp = 0.0
        self._lp_a = 1.0 if cfg.froude_filter_s <= 0.0 else min(1.0, cfg.dt / cfg.froude_filter_s)
        self._stab_k = cfg.g / cfg.hip_height  # Ω_stab = g/(h f²) = (g/h) T²
        self._k_fb = cfg.foothold_feedback * math.sqrt(cfg.nominal_base_height / cfg.g)
        self._apex = cfg.swing_apex_m
        self._nominal = [tuple(n) for n in cfg.nominal_feet]
        self._tick = 0
        self._phi1 = 0.0
        p = GAITS[gait]
        self._gait = gait
        self._target = gait
        self._active = False
        self._n = 0.0
        self._D = 0.0
        self._step = 1.0
        self._eq47: Eq47Bounds | None = None
        self._T0 = self._T1 = self._T = p.period_s
        self._d0 = self._d1 = self._d = p.duty
        self._th0 = list(p.offsets)
        self._th1 = list(p.offsets)
        self._dth = [0.0, 0.0, 0.0, 0.0]
        self._th = list(p.offsets)
        self._w2 = 1.0
        self._from_label = gait
        self._t_start = 0.0
        self._contact = [True, True, True, True]
        self._hold = [list(map(float, f)) for f in feet]
        self._lift = [list(h) for h in self._hold]
        self._goal = [list(h) for h in self._hold]
        self._last_p = [list(h) for h in self._hold]
        self._s0 = [0.0, 0.0, 0.0, 0.0]
        self._last_s = [0.0, 0.0, 0.0, 0.0]
        self._buf = [0.0] * _NF
        self._bbuf = [False] * 12
        self.reference = GaitReference.allocate()

    # ------------------------------------------------------------------ state
    @property
    def gait(self) -> Gait:
        """Current ("from") gait."""
        return self._gait

    @property
    def target_gait(self) -> Gait:
        return self._target

    @property
    def in_transition(self) -> bool:
        return self._active

    @property
    def time_s(self) -> float:
        """Time of the next tick, s."""
        return self._tick * self._dt

    @property
    def open_transition(self) -> TransitionRecord | None:
        """The transition in progress (``t_end`` None), or None."""
        if not self._active:
            return None
        return TransitionRecord(self._from_label, self._target, self._t_start, None)

    # ------------------------------------------------------------ transitions
    def _begin(self, new: Gait, omega: float, t: float) -> None:
        if self._active:  # restart from the blended state of the previous tick
            from_label = self._target if self._w2 >= 0.5 else self._from_label
            T0, d0, th0 = self._T, self._d, list(self._th)
        else:
            from_label = self._gait
            p0 = GAITS[from_label]
            T0, d0, th0 = p0.period_s, p0.duty, list(p0.offsets)
        p1 = GAITS[new]
        D, step, eq47, dth = plan_transition(self.config, from_label, new, T0, th0, omega, self._stab_k)
        self._from_label = from_label
        self._target = new
        self._active = True
        self._n = 0.0
        self._D = D
        self._step = step
        self._eq47 = eq47
        self._T0, self._d0, self._th0 = T0, d0, th0
        self._T1, self._d1, self._th1 = p1.period_s, p1.duty, list(p1.offsets)
        self._dth = dth
        self._t_start = t

    # ------------------------------------------------------------------- tick
    def update(self, cmd: VelocityCommand, state: PlanarBaseState) -> GaitReference:
        """Advance one tick (dt) and return the (shared, overwritten) :class:`GaitReference`."""
        cfg = self.config
        dt = self._dt
        pos = state.position_world
        if pos.__class__ is np.ndarray:
            pos = pos.tolist()
        vel = state.velocity_world
        if vel.__class__ is np.ndarray:
            vel = vel.tolist()
        bx = pos[0]
        by = pos[1]
        yaw = float(state.yaw)
        vx = vel[0]
        vy = vel[1]
        cvx = cmd.vx
        cvy = cmd.vy
        cwz = cmd.wz
        # Ω from the low-passed estimated speed: gait selection must not react to the
        # estimator's transients (the body settling on its feet read as 0.1 m/s and
        # triggered stand → amble → stand within 0.1 s on b1_z1).
        self._v2_lp += self._lp_a * (vx * vx + vy * vy - self._v2_lp)
        v2 = self._v2_lp
        if cfg.froude_uses_command:
            c2 = cvx * cvx + cvy * cvy
            if c2 > v2:
                v2 = c2
        omega = v2 * self._inv_gh
        t = self._tick * dt

        # ---- gait request / transition progress
        req = cmd.gait
        if req == "auto":
            req = (
                self._target
                if self._active
                else select_froude_gait(self._target, omega, cfg.froude_hysteresis)
            )
        if req is not self._target:
            self._begin(req, omega, t)  # type: ignore[arg-type]
        elif self._active:
            n = self._n + self._step
            e = self._eq47
            if e is not None:
                D = self._D
                if e[0]:
                    if omega >= e[2]:
                        nj = 1.0 + (omega - e[3]) / (e[4] - e[3]) * D
                        if nj > n:
                            n = nj
                elif omega <= e[1]:
                    nj = 1.0 + (e[4] - omega) / (e[4] - e[3]) * D
                    if nj > n:
                        n = nj
            self._n = n
        done = False
        if self._active:
            D = self._D
            if self._n >= D - 1e-9 * (D + 1.0):
                done = True
                w2 = 1.0
                T = self._T1
                d = self._d1
                th = self._th1
            else:
                w2 = self._n / D
                w1 = 1.0 - w2
                T = w1 * self._T0 + w2 * self._T1
                d = w1 * self._d0 + w2 * self._d1
                th0 = self._th0
                dth = self._dth
                th = [_wrap(th0[0] + dth[0] * w2), _wrap(th0[1] + dth[1] * w2)]
                th.append(_wrap(th0[2] + dth[2] * w2))
                th.append(_wrap(th0[3] + dth[3] * w2))
            self._T = T
            self._d = d
            self._th = th
            self._w2 = w2
        else:
            w2 = 1.0
            T = self._T
            d = self._d
            th = self._th

        # ---- legs
        phi1 = self._phi1
        buf = self._buf
        bb = self._bbuf
        contact = self._contact
        hold = self._hold
        ground = cfg.ground_z
        lim_x, lim_y, lim_z = cfg.foothold_limits
        apex = self._apex
        k_fb = self._k_fb
        one_m_d = 1.0 - d
        for i in range(4):
            ph = phi1 + th[i]
            if ph >= 1.0:
                ph -= 1.0
            c = ph < d
            prev = contact[i]
            if c:
                h = hold[i]
                if not prev:  # touchdown: hold the swing target (or, if cut short, where the foot is)
                    if self._last_s[i] >= 0.95:
                        g = self._goal[i]
                        h[0], h[1], h[2] = g[0], g[1], g[2]
                    else:
                        lp = self._last_p[i]
                        h[0], h[1], h[2] = lp[0], lp[1], self._goal[i][2]
                px, py, pz = h
                vxr = vyr = vzr = 0.0
                fx, fy, fz = px, py, pz
                s = 0.0
            else:
                s_raw = (ph - d) / one_m_d
                if prev:  # lift-off
                    lift = self._lift[i]
                    h = hold[i]
                    lift[0], lift[1], lift[2] = h[0], h[1], h[2]
                    # a leg can enter swing past s = 0 (duty/offsets moving in a blend, or a
                    # gait started mid-cycle): rescale the remaining swing to [0, 1] so the
                    # reference still starts at the lift-off point. A swing entered very late is
                    # fast; one shorter than a tick ends as a cut-short touchdown in place.
                    self._s0[i] = s_raw
                s0 = self._s0[i]
                rem = 1.0 - s0
                inv = 1.0 / rem if rem > 1e-6 else 1e6
                s = (s_raw - s0) * inv
                if s < 0.0:
                    s = 0.0
                elif s > 1.0:
                    s = 1.0
                lead = T * (one_m_d * (1.0 - s_raw) + 0.5 * d)
                nx, ny = self._nominal[i]
                fx, fy, fz = raibert_foothold(
                    bx, by, yaw, nx, ny, ground, cvx, cvy, cwz, vx, vy, lead, k_fb, lim_x, lim_y, lim_z
                )
                g = self._goal[i]
                g[0], g[1], g[2] = fx, fy, fz
                lift = self._lift[i]
                s2 = s * s
                u = 1.0 - s
                u2 = u * u
                mj = s2 * s * (10.0 + s * (-15.0 + 6.0 * s))
                dmj = 30.0 * s2 * u2
                bump = 64.0 * s2 * s * u2 * u
                dbump = 192.0 * s2 * u2 * (1.0 - 2.0 * s)
                sdot = inv / (T * one_m_d)  # ds/dt, 1/s (goal motion not differentiated)
                ex = fx - lift[0]
                ey = fy - lift[1]
                ez = fz - lift[2]
                px = lift[0] + ex * mj
                py = lift[1] + ey * mj
                pz = lift[2] + ez * mj + apex * bump
                vxr = ex * dmj * sdot
                vyr = ey * dmj * sdot
                vzr = (ez * dmj + apex * dbump) * sdot
                lp = self._last_p[i]
                lp[0], lp[1], lp[2] = px, py, pz
                self._last_s[i] = s
            contact[i] = c
            cf = 1.0 if c else 0.0
            buf[i] = cf
            buf[4 + i] = px
            buf[8 + i] = py
            buf[12 + i] = pz
            buf[16 + i] = cf
            buf[20 + i] = pz
            buf[26 + i] = ph
            buf[30 + i] = s
            buf[34 + i] = th[i]
            j = 38 + 3 * i
            buf[j] = vxr
            buf[j + 1] = vyr
            buf[j + 2] = vzr
            j += 12
            buf[j] = fx
            buf[j + 1] = fy
            buf[j + 2] = fz
            bb[i] = c
            bb[4 + i] = c and not prev
            bb[8 + i] = prev and not c

        stab = self._stab_k * T * T
        active = self._active
        buf[24] = stab
        buf[25] = 1.0 if active else 0.0
        ref = self.reference
        ref._floats[:] = buf
        ref._bools[:] = bb
        ref.kappa = active
        ref.froude = omega
        ref.froude_stab = stab
        ref.gait = self._from_label if active else self._gait
        ref.target_gait = self._target
        ref.blend = w2
        ref.period_s = T
        ref.duty = d
        ref.t_s = t

        # ---- advance
        phi1 += dt / T
        if phi1 >= 1.0:
            phi1 -= 1.0
        self._phi1 = phi1
        self._tick += 1
        if done:
            self.transitions.append(TransitionRecord(self._from_label, self._target, self._t_start, t))
            self._gait = self._target
            self._from_label = self._target
            self._active = False
            self._th = list(self._th1)
        return ref


__all__ = [
    "GaitReference",
    "GaitScheduler",
    "PlanarBaseState",
    "SchedulerConfig",
    "TransitionMethod",
    "TransitionRecord",
    "VelocityCommand",
]
