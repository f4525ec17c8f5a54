"""Gaits as data for the bio-inspired gait scheduler (BGS, thesis Ch. 4 and §5.2.2).

A gait is three parameters (thesis §4.2.2): the period ``T`` (s), the duty factor
``d`` (fraction of the cycle a leg is in stance) and one phase offset ``θ_i`` per
leg relative to leg 1 (``φ_i = (φ_1 + θ_i) mod 1``). Leg order is
``robots.description.FOOT_ORDER`` = (FL, FR, RL, RR): the thesis trot
``0, .5, .5, 0`` pairs FL with RR and FR with RL.

Rows come from Table 5.1 (trot, run, bound, pronk, amble, the "Unnatural" row as
``limp``, hop) and Table 4.1 (walking trot, and its amble row as ``amble_ch4``,
which differs from Table 5.1's amble). ``stand`` is ours: duty 1.0 (never swings).

Froude operating ranges (Table 4.2, eq 4.2 ``Ω = v²/(g h)``, h = max leg length)
apply to the Ch. 4 ladder only, :data:`FROUDE_LADDER`. :func:`select_froude_gait`
picks the next rung with a hysteresis band so Ω hovering on a boundary does not
make the scheduler chatter between two gaits.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from enum import StrEnum
from types import MappingProxyType

from lta_control.errors import LtaError


class GaitError(LtaError, ValueError):
    """Invalid gait data, scheduler configuration or gait request."""


class Gait(StrEnum):
    """Gaits the BGS can generate. Values are the lower-case names used in logs and configs."""

    stand = "stand"
    trot = "trot"
    run = "run"
    bound = "bound"
    pronk = "pronk"
    limp = "limp"
    amble = "amble"
    hop = "hop"
    walking_trot = "walking_trot"
    amble_ch4 = "amble_ch4"


@dataclass(frozen=True)
class GaitParams:
    """One gait's design parameters (a row of Table 4.1 / 5.1).

    gait: which gait this row describes.
    period_s: gait (stride) period T, s.
    duty: duty factor d in (0, 1]; a leg is in stance while its phase φ_i < d.
    offsets: phase offsets θ_i in [0, 1) for (FL, FR, RL, RR), cycles.
    """

    gait: Gait
    period_s: float
    duty: float
    offsets: tuple[float, float, float, float]

    def __post_init__(self) -> None:
        if not self.period_s > 0.0:
            raise GaitError(f"GaitParams({self.gait}).period_s must be > 0 s, got {self.period_s!r}")
        if not 0.0 < self.duty <= 1.0:
            raise GaitError(f"GaitParams({self.gait}).duty must be in (0, 1], got {self.duty!r}")
        if len(self.offsets) != 4 or not all(0.0 <= o < 1.0 for o in self.offsets):
            raise GaitError(
                f"GaitParams({self.gait}).offsets must be 4 values in [0, 1) (FL, FR, RL, RR), "
                f"got {self.offsets!r}"
            )
        object.__setattr__(self, "offsets", tuple(float(o) for o in self.offsets))

    @property
    def frequency_hz(self) -> float:
        """Stride frequency f = 1/T, Hz."""
        return 1.0 / self.period_s

    def froude_stab(self, g: float, h: float) -> float:
        """Ω_stab = g / (h f²) (thesis §5.2.2, [109]): dimensionless inherent stability.

        g: gravity, m/s². h: hip height, m.
        """
        f = self.frequency_hz
        return g / (h * f * f)


def _row(gait: Gait, period_s: float, duty: float, *offsets: float) -> tuple[Gait, GaitParams]:
    return gait, GaitParams(gait, period_s, duty, offsets)  # type: ignore[arg-type]


#: Every gait the scheduler knows, read-only.
#: ``stand``'s period (0.5 s) only enters Ω_stab (β_G) and transition durations
#: (eq 4.5 uses the period in ticks); with duty 1.0 no leg ever swings.
GAITS: Mapping[Gait, GaitParams] = MappingProxyType(
    dict(
        [
            _row(Gait.stand, 0.50, 1.00, 0.00, 0.00, 0.00, 0.00),
            # Table 5.1
            _row(Gait.trot, 0.40, 0.50, 0.00, 0.50, 0.50, 0.00),
            _row(Gait.run, 0.30, 0.40, 0.00, 0.50, 0.50, 0.00),
            _row(Gait.bound, 0.40, 0.40, 0.00, 0.00, 0.50, 0.50),
            _row(Gait.pronk, 0.50, 0.50, 0.00, 0.00, 0.00, 0.00),
            _row(Gait.amble, 0.50, 0.55, 0.00, 0.50, 0.25, 0.75),
            _row(Gait.limp, 0.40, 0.50, 0.05, 0.50, 0.50, 0.00),  # Table 5.1 "Unnatural"
            _row(Gait.hop, 0.30, 0.50, 0.00, 0.00, 0.00, 0.00),
            # Table 4.1
            _row(Gait.walking_trot, 0.50, 0.60, 0.00, 0.50, 0.50, 0.00),
            _row(Gait.amble_ch4, 1.00, 0.80, 0.00, 0.75, 0.50, 0.25),
        ]
    )
)

#: Ch. 4 gait ladder in increasing Froude number; the only gaits "auto" selects.
FROUDE_LADDER: tuple[Gait, ...] = (Gait.stand, Gait.amble_ch4, Gait.walking_trot, Gait.trot, Gait.run)

#: Operating Froude range [lb, ub) per ladder gait (run's ub 1.0 is inclusive: Ω_crit).
#: Table 4.2 is garbled in our copy of the thesis (the walking-trot column is empty and
#: trot reads 0.74/0.74); we read it as contiguous ranges on the ladder, boundaries
#: 0.0009 (stand|amble), 0.0024 (amble|walking trot), 0.1517 (walking trot|trot) and
#: 0.74 (trot|run). Stand below the amble's lower bound is our addition.
FROUDE_BOUNDS: Mapping[Gait, tuple[float, float]] = MappingProxyType(
    {
        Gait.stand: (0.0, 0.0009),
        Gait.amble_ch4: (0.0009, 0.0024),
        Gait.walking_trot: (0.0024, 0.1517),
        Gait.trot: (0.1517, 0.74),
        Gait.run: (0.74, 1.0),
    }
)

_LADDER_INDEX: Mapping[Gait, int] = MappingProxyType({g: i for i, g in enumerate(FROUDE_LADDER)})


def ladder_index(gait: Gait) -> int | None:
    """Position of ``gait`` on :data:`FROUDE_LADDER`, or None when it is not a ladder gait."""
    return _LADDER_INDEX.get(gait)


def froude_gait(omega: float) -> Gait:
    """Ladder gait whose operating range contains Ω (no hysteresis); run for Ω ≥ 0.74."""
    for g in FROUDE_LADDER:
        if omega < FROUDE_BOUNDS[g][1]:
            return g
    return FROUDE_LADDER[-1]


def select_froude_gait(current: Gait, omega: float, hysteresis: float = 0.1) -> Gait:
    """Next gait for Froude number Ω from ``current``, at most one ladder rung away.

    Shift up when Ω ≥ ub·(1 + hysteresis), down when Ω < lb·(1 − hysteresis), where
    [lb, ub) is ``current``'s range in :data:`FROUDE_BOUNDS`: a boundary b is crossed
    upwards at b(1+h) and downwards at b(1−h), so Ω oscillating by less than ±h·b
    around b never switches gait. A non-ladder ``current`` (e.g. bound) goes straight to
    the ladder gait whose range contains Ω (one transition, no hysteresis).
    """
    i = _LADDER_INDEX.get(current)
    if i is None:
        return froude_gait(omega)
    lb, ub = FROUDE_BOUNDS[current]
    if i + 1 < len(FROUDE_LADDER) and omega >= ub * (1.0 + hysteresis):
        return FROUDE_LADDER[i + 1]
    if i > 0 and omega < lb * (1.0 - hysteresis):
        return FROUDE_LADDER[i - 1]
    return current
