"""Gait transitions of the bio-inspired gait scheduler (thesis eqs 4.4-4.8, Ch. 5 eqs 5.2, 5.3).

How a transition from one gait row to another is laid out when it is requested: its
length D (control ticks), how far its progress n advances per tick, the Froude bounds
that let eq 4.7 speed it up, and which way round the phase circle each leg's offset
moves (eq 4.8). Pure functions of the gait table (:mod:`lta_control.gait.gait_table`)
and the scheduler's settings; :class:`~lta_control.gait.scheduler.GaitScheduler` keeps
the transition's state and blends period, duty and offsets with ``w2 = n/D`` every tick.

Units: D and n count ticks of ``SchedulerConfig.dt`` s; periods in s; Froude numbers Ω
are dimensionless; phase offsets θ are fractions of a gait cycle.
"""

from __future__ import annotations

import math
from typing import NamedTuple

from lta_control.gait.gait_table import FROUDE_BOUNDS, GAITS, Gait, ladder_index
from lta_control.gait.scheduler_types import SchedulerConfig, TransitionMethod

#: (up, Ω_cur^lb, Ω_cur^ub, Ω_new^lb, Ω_new^ub) of eq 4.7 for a shift between adjacent ladder gaits
Eq47Bounds = tuple[bool, float, float, float, float]


class TransitionPlan(NamedTuple):
    """A transition as laid out on its request tick.

    ticks: D, its length in ticks (0: a hard switch). step: progress n per tick (δ of
    eq 5.3 for ``arbitrary``, else 1). eq47: the Froude bounds of eq 4.7, or None (n then
    advances by ``step`` only). dth: (4,) change of each leg's phase offset, cycles.
    """

    ticks: float
    step: float
    eq47: Eq47Bounds | None
    dth: list[float]


def plan_transition(
    cfg: SchedulerConfig,
    from_label: Gait,
    new: Gait,
    T0: float,
    th0: list[float],
    omega: float,
    stab_k: float,
) -> TransitionPlan:
    """Lay out the transition from ``from_label`` (period ``T0`` s, offsets ``th0``, the
    blended ones when a running transition is abandoned) to the gait row ``new``, requested
    at Froude number ``omega``; ``stab_k`` = g/h of Ω_stab = (g/h) T² (1/s²)."""
    p1 = GAITS[new]
    T1 = p1.period_s
    dt = cfg.dt
    mean_ticks = 0.5 * (T0 + T1) / dt  # (D_current + D_new)/2, eq 4.5
    method = cfg.method
    step = 1.0
    eq47 = None
    if method is TransitionMethod.hard:
        D = 0.0
    elif method is TransitionMethod.linear:
        D = mean_ticks
    elif method is TransitionMethod.bio:
        # eq 4.6; Ω* ≥ Ω_crit gives C ≤ 0: we clamp to a 1-tick transition.
        C = max(0.0, 1.0 - omega / cfg.froude_crit) * cfg.c_max
        D = max(1.0, mean_ticks * C)
        eq47 = eq47_bounds(from_label, new)
    else:  # arbitrary, eqs 5.2, 5.3
        C = math.exp(-2.0 * omega)
        D = max(1.0, mean_ticks * C)
        step = 1.0 + (stab_k * T0 * T0) / (stab_k * T1 * T1)
    if method is TransitionMethod.linear:
        dth = [b - a for a, b in zip(th0, p1.offsets, strict=True)]
    else:  # eq 4.8 along the shortest way round the phase circle (ties go backwards)
        dth = [((b - a + 0.5) % 1.0) - 0.5 for a, b in zip(th0, p1.offsets, strict=True)]
    return TransitionPlan(D, step, eq47, dth)


def eq47_bounds(cur: Gait, new: Gait) -> Eq47Bounds | None:
    """(up, Ω_cur^lb, Ω_cur^ub, Ω_new^lb, Ω_new^ub) for adjacent ladder gaits, else None.

    Eq 4.7 needs the bounds of the current and the shift-up/-down gait; for a pair that is
    not adjacent on :data:`~lta_control.gait.gait_table.FROUDE_LADDER` there are none and n
    advances 1/tick.
    """
    i, j = ladder_index(cur), ladder_index(new)
    if i is None or j is None or abs(i - j) != 1:
        return None
    lb, ub = FROUDE_BOUNDS[cur]
    nlb, nub = FROUDE_BOUNDS[new]
    return (j > i, lb, ub, nlb, nub)


__all__ = ["Eq47Bounds", "TransitionPlan", "eq47_bounds", "plan_transition"]
