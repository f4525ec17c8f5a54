"""Gait table of the bio-inspired gait scheduler (thesis Table 4.1, Table 5.1) and the Froude
ladder's gait selection with hysteresis (eq 4.2).

Expected numbers are worked out by hand in the comments, not by calling the scheduler's code.
"""

from __future__ import annotations

import itertools

import pytest
from gait_scheduler_helpers import HIP, G

from lta_control.gait.gait_table import FROUDE_BOUNDS, FROUDE_LADDER, GAITS, Gait, select_froude_gait

# ----------------------------------------------------------------------------- table


def test_gait_table_rows_and_read_only():
    assert {g.value for g in Gait} == {
        "stand",
        "trot",
        "run",
        "bound",
        "pronk",
        "limp",
        "amble",
        "hop",
        "walking_trot",
        "amble_ch4",
    }
    assert set(GAITS) == set(Gait)
    assert GAITS[Gait.limp].offsets == (0.05, 0.5, 0.5, 0.0)  # Table 5.1 "Unnatural"
    assert GAITS[Gait.amble].offsets == (0.0, 0.5, 0.25, 0.75)  # Table 5.1
    assert GAITS[Gait.amble_ch4].offsets == (0.0, 0.75, 0.5, 0.25)  # Table 4.1
    assert (GAITS[Gait.amble_ch4].period_s, GAITS[Gait.amble_ch4].duty) == (1.0, 0.8)
    assert (GAITS[Gait.walking_trot].period_s, GAITS[Gait.walking_trot].duty) == (0.5, 0.6)
    assert GAITS[Gait.stand].duty == 1.0
    # trot pairs FL with RR
    trot = GAITS[Gait.trot].offsets
    assert trot[0] == trot[3] and trot[1] == trot[2] and trot[0] != trot[1]
    # Ω_stab = g/(h f²): trot f = 2.5 Hz -> 9.81/(0.42·6.25) = 3.7371
    assert GAITS[Gait.trot].froude_stab(G, HIP) == pytest.approx(3.737142857, rel=1e-9)
    assert GAITS[Gait.run].frequency_hz == pytest.approx(1 / 0.3)
    with pytest.raises(TypeError):
        GAITS[Gait.trot] = GAITS[Gait.run]  # type: ignore[index]
    # contiguous bounds on the ladder
    for lo, hi in itertools.pairwise(FROUDE_LADDER):
        assert FROUDE_BOUNDS[lo][1] == FROUDE_BOUNDS[hi][0]
    assert FROUDE_BOUNDS[Gait.trot] == (0.1517, 0.74)


def test_select_froude_gait_hysteresis():
    b = 0.1517
    assert select_froude_gait(Gait.walking_trot, b * 1.09) is Gait.walking_trot
    assert select_froude_gait(Gait.walking_trot, b * 1.10) is Gait.trot
    assert select_froude_gait(Gait.trot, b * 0.91) is Gait.trot
    assert select_froude_gait(Gait.trot, b * 0.89) is Gait.walking_trot
    # one rung at a time, even far away
    assert select_froude_gait(Gait.stand, 0.9) is Gait.amble_ch4
    # off the ladder: straight to the gait whose range holds Ω
    assert select_froude_gait(Gait.bound, 0.5) is Gait.trot
