"""Bio-inspired gait scheduler (thesis Ch. 4 §4.2.2, Ch. 5 §5.2.2): contact patterns, the Froude
ladder in "auto", the β_L / β_G outputs and input validation. Transitions:
``test_gait_transitions.py``; footholds and swing: ``test_swing_footholds.py``; the gait table:
``test_gait_table.py``.

Expected numbers are worked out by hand in the comments, not by calling the scheduler's code.
"""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from gait_scheduler_helpers import (
    ALL_GAITS,
    BASE_H,
    DT,
    FEET0,
    HIP,
    LEG,
    NOMINAL,
    G,
    circ_dist,
    config,
    speed_for,
    state,
)

from lta_control.gait.gait_table import FROUDE_BOUNDS, FROUDE_LADDER, GAITS, Gait, GaitError
from lta_control.gait.scheduler import GaitScheduler, PlanarBaseState, SchedulerConfig, VelocityCommand

# ----------------------------------------------------------------------------- contacts


def simulate(sched: GaitScheduler, cmd: VelocityCommand, ticks: int, st: PlanarBaseState | None = None):
    st = st or state()
    c, lo, td, kap = [], [], [], []
    for _ in range(ticks):
        r = sched.update(cmd, st)
        c.append(r.c_ref.copy())
        lo.append(r.liftoff.copy())
        td.append(r.touchdown.copy())
        kap.append(r.kappa)
    return np.array(c), np.array(lo), np.array(td), np.array(kap)


@pytest.mark.parametrize("gait", ALL_GAITS)
def test_contact_pattern_matches_table_row(gait):
    row = GAITS[gait]
    P = round(row.period_s / DT)  # ticks per period
    sched = GaitScheduler(config(), FEET0, gait)
    c, lo, td, kap = simulate(sched, VelocityCommand(gait=gait), 6 * P)
    assert not kap.any()
    if gait is Gait.stand:
        assert c.all() and not lo.any() and not td.any()
        return
    lifts = []
    for leg in range(4):
        ticks = np.flatnonzero(lo[:, leg])
        ticks = ticks[ticks >= P]  # skip the first cycle (legs may start mid-swing)
        assert len(ticks) >= 4
        # period: one lift-off per period, ±1 tick
        assert np.all(np.abs(np.diff(ticks) - P) <= 1)
        # duty: stance ticks per cycle between consecutive lift-offs
        for a, b in itertools.pairwise(ticks):
            assert abs(c[a:b, leg].sum() - row.duty * P) <= 1
        # touchdown exactly once per cycle
        assert abs(td[ticks[0] : ticks[-1], leg].sum() - (len(ticks) - 1)) == 0
        lifts.append(ticks[0])
    # phase lags: leg i lifts off θ_1 − θ_i cycles after leg 1 (φ_i = φ_1 + θ_i)
    th = row.offsets
    for leg in range(1, 4):
        lag = ((lifts[leg] - lifts[0]) / P) % 1.0
        assert circ_dist(lag, (th[0] - th[leg]) % 1.0) <= 1.0 / P + 1e-9


# ----------------------------------------------------------------------------- Froude auto


def test_froude_auto_walks_the_ladder_up_and_down():
    a, vmax = 0.1, 2.3  # m/s², m/s (thesis §4.3.1 uses 0.1 m/s²)
    n_up = round(vmax / a / DT)
    speeds = [a * k * DT for k in range(n_up)] + [vmax - a * k * DT for k in range(n_up)] + [0.0] * 2000
    omegas = [v * v / (G * LEG) for v in speeds]
    sched = GaitScheduler(config(), FEET0, Gait.stand)
    cmd = VelocityCommand(gait="auto")
    for v in speeds:
        sched.update(cmd, state(v))
    recs = sched.transitions
    ladder = list(FROUDE_LADDER)
    expected = list(itertools.pairwise(ladder)) + list(itertools.pairwise(ladder[::-1]))
    assert [(r.from_gait, r.to_gait) for r in recs] == expected
    hyst = 0.1
    prev_end = -1
    for r in recs:
        ks = round(r.t_start / DT)
        up = ladder.index(r.to_gait) > ladder.index(r.from_gait)
        b = FROUDE_BOUNDS[r.from_gait][1] if up else FROUDE_BOUNDS[r.from_gait][0]
        thr = b * (1 + hyst) if up else b * (1 - hyst)

        def beyond(k, up=up, thr=thr):
            return omegas[k] >= thr if up else omegas[k] < thr

        assert beyond(ks), (r, omegas[ks], thr)
        # first tick beyond the threshold, or the tick after the previous transition ended
        assert not beyond(ks - 1) or ks - 1 == prev_end, (r, omegas[ks - 1], thr)
        prev_end = round(r.t_end / DT)
    assert sched.gait is Gait.stand


@pytest.mark.parametrize("start", [Gait.walking_trot, Gait.trot])
def test_froude_auto_no_chatter_at_a_boundary(start):
    b = 0.1517  # walking_trot | trot
    sched = GaitScheduler(config(), FEET0, start)
    rng = np.random.default_rng(0)
    for k in range(4000):
        omega = b * (1 + 0.06 * math.sin(2 * math.pi * k * DT / 0.3) + 0.02 * rng.uniform(-1, 1))
        r = sched.update(VelocityCommand(gait="auto"), state(speed_for(omega)))
        assert not r.kappa
    assert sched.transitions == [] and sched.gait is start


def test_froude_uses_the_larger_of_estimated_and_commanded_speed():
    # standing still with a 1 m/s command: Ω = 1²/(9.81·0.5) = 0.2039 from the command
    # (the estimate is 0: a robot in stand could never get moving on v_est alone)
    cmd = VelocityCommand(1.0, 0.0, 0.0, "auto")
    sched = GaitScheduler(config(), FEET0, Gait.stand)
    r = sched.update(cmd, state(0.0))
    assert r.froude == pytest.approx(0.2038736, rel=1e-6)
    assert r.kappa and r.target_gait is Gait.amble_ch4  # one rung only
    # decelerating robot (v_est 1 m/s, command 0): Ω stays 0.2039 from the estimate
    sched = GaitScheduler(config(), FEET0, Gait.trot)
    r = sched.update(VelocityCommand(0.0, 0.0, 0.0, "auto"), state(0.6, vy=0.8))
    assert r.froude == pytest.approx(0.2038736, rel=1e-6) and not r.kappa
    # estimate only (thesis): the command is ignored
    sched = GaitScheduler(config(froude_uses_command=False), FEET0, Gait.stand)
    r = sched.update(cmd, state(0.0))
    assert r.froude == 0.0 and not r.kappa


# ----------------------------------------------------------------------------- outputs


def test_beta_layout_and_values():
    sched = GaitScheduler(config(), FEET0, Gait.trot)
    ref0 = sched.reference
    buffers = (ref0.beta_L, ref0.p_ref, ref0.c_ref)
    for k in range(260):
        gait = Gait.trot if k < 150 else Gait.run
        r = sched.update(VelocityCommand(0.3, 0.0, 0.0, gait), state(0.3, x=0.3 * k * DT))
        assert r is ref0 and (r.beta_L, r.p_ref, r.c_ref) == buffers
        bl, bg = r.beta_L, r.beta_G
        assert bl.shape == (16,) and bg.shape == (10,)
        assert np.array_equal(bl[0:4], r.c_ref.astype(float))
        assert np.array_equal(bl[4:8], r.p_ref[:, 0])
        assert np.array_equal(bl[8:12], r.p_ref[:, 1])
        assert np.array_equal(bl[12:16], r.p_ref[:, 2])
        assert np.array_equal(bg[0:4], r.c_ref.astype(float))
        assert np.array_equal(bg[4:8], r.p_ref[:, 2])
        assert bg[8] == r.froude_stab
        assert bg[9] == (1.0 if r.kappa else 0.0)
        assert r.kappa == (k >= 150)  # trot->run at Ω = 0.018: 172 ticks, still running at 259
        if k < 150:
            # Ω_stab(trot) = 9.81·0.4²/0.42 = 3.73714
            assert bg[8] == pytest.approx(3.737142857)
            # Ω = 0.3²/(9.81·0.5) = 0.018349
            assert r.froude == pytest.approx(0.0183486, rel=1e-5)
            assert (r.gait, r.target_gait, r.blend) == (Gait.trot, Gait.trot, 1.0)
        elif k == 259:
            assert (r.gait, r.target_gait) == (Gait.trot, Gait.run)
            assert 0.0 < r.blend < 1.0
            assert bg[8] == pytest.approx(G * r.period_s**2 / HIP)
    with pytest.raises(ValueError):
        r.p_ref[0, 0] = 1.0  # read-only views


# ----------------------------------------------------------------------------- validation


@pytest.mark.parametrize(
    ("field", "value"),
    [
        ("dt", 0.0),
        ("max_leg_length", -1.0),
        ("hip_height", float("nan")),
        ("froude_hysteresis", 0.7),
        ("swing_apex_ratio", 1.5),
        ("method", "fast"),
        ("nominal_feet", ((0.1, 0.1),)),
        ("foothold_limits", (0.3, -0.2, 0.1)),
    ],
)
def test_config_validation_names_field(field, value):
    kw = dict(
        dt=DT,
        max_leg_length=LEG,
        hip_height=HIP,
        nominal_base_height=BASE_H,
        nominal_feet=NOMINAL,
    )
    kw[field] = value
    with pytest.raises(GaitError, match=field):
        SchedulerConfig(**kw)


def test_command_and_scheduler_validation():
    assert VelocityCommand(gait="trot").gait is Gait.trot
    with pytest.raises(GaitError, match="gallop"):
        VelocityCommand(gait="gallop")
    with pytest.raises(GaitError, match="vx"):
        VelocityCommand(vx=float("inf"))
    with pytest.raises(GaitError, match="feet_world"):
        GaitScheduler(config(), np.zeros((3, 3)))
    assert config().swing_apex_m == pytest.approx(0.105)
