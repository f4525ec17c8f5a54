"""Gait transitions of the bio-inspired gait scheduler (thesis eqs 4.4-4.8, Ch. 5 eqs 5.2, 5.3):
kappa on exactly the transition's ticks, durations by hand, eq 4.7's speed-up, retargeting
mid-transition and the phase offsets' way round the circle.

Expected numbers are worked out by hand in the comments, not by calling the scheduler's code.
"""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from gait_scheduler_helpers import ALL_GAITS, DT, FEET0, GROUND, HIP, G, circ_dist, config, speed_for, state

from lta_control.gait.gait_table import FROUDE_LADDER, GAITS, Gait
from lta_control.gait.scheduler import GaitScheduler, TransitionMethod, VelocityCommand

# ----------------------------------------------------------------------------- transitions


def expected_ticks(method: TransitionMethod, a: Gait, b: Gait, omega: float = 0.0) -> float:
    """Transition length in ticks by hand (request tick to completion tick)."""
    Ta, Tb = GAITS[a].period_s, GAITS[b].period_s
    mean = (Ta / DT + Tb / DT) / 2.0
    if method is TransitionMethod.hard:
        return 0
    if method is TransitionMethod.linear:
        return math.ceil(mean - 1e-6)
    if method is TransitionMethod.bio:
        C = max(0.0, 1.0 - omega) * 2.0
        return math.ceil(max(1.0, mean * C) - 1e-6)
    C = math.exp(-2.0 * omega)
    delta = 1.0 + (G / (HIP / Ta**2)) / (G / (HIP / Tb**2))
    return math.ceil(max(1.0, mean * C) / delta - 1e-6)


def run_transition(method, a, b, omega=0.0, pre=3, post=3, vx_of_tick=None, max_ticks=5000):
    """Start in a, request b at tick `pre`; return (scheduler, kappa list, request tick, refs)."""
    sched = GaitScheduler(config(method), FEET0, a)
    kap, params = [], []
    k = 0
    v0 = speed_for(omega)
    done_at = None
    p_prev = FEET0.copy()
    while k < max_ticks:
        vx = v0 if vx_of_tick is None else vx_of_tick(k)
        r = sched.update(VelocityCommand(gait=a if k < pre else b), state(vx))
        # a swing always starts where the foot is, even when a blend drops a leg into
        # swing past φ = d (or a gait starts with legs mid-swing); feet never go underground
        lo = r.liftoff
        assert np.array_equal(r.p_ref[lo], p_prev[lo]), (a, b, k)
        assert r.p_ref[:, 2].min() >= GROUND - 1e-12
        p_prev = r.p_ref.copy()
        kap.append(r.kappa)
        params.append((r.period_s, r.duty, tuple(r.offsets), r.gait, r.blend))
        if k >= pre and not r.kappa and done_at is None:
            done_at = k
        if done_at is not None and k >= done_at + post:
            break
        k += 1
    return sched, kap, pre, params


@pytest.mark.parametrize("method", list(TransitionMethod))
def test_every_ordered_pair_finishes_with_exact_kappa(method):
    for a, b in itertools.permutations(ALL_GAITS, 2):
        sched, kap, k0, params = run_transition(method, a, b)
        assert len(sched.transitions) == 1, (a, b)
        rec = sched.transitions[0]
        assert (rec.from_gait, rec.to_gait) == (a, b)
        assert rec.t_start == pytest.approx(k0 * DT)
        k_end = round(rec.t_end / DT)
        assert kap == [k0 <= k <= k_end for k in range(len(kap))], (a, b)
        n = k_end - k0
        exp = expected_ticks(method, a, b)
        adjacent = (
            a in FROUDE_LADDER
            and b in FROUDE_LADDER
            and abs(FROUDE_LADDER.index(a) - FROUDE_LADDER.index(b)) == 1
        )
        if method is TransitionMethod.bio and adjacent:
            assert 1 <= n <= exp, (a, b)  # eq 4.7 may finish early (Ω = 0 is below any down gait)
        else:
            assert n == exp, (a, b, n, exp)
        # request tick still shows the old gait (unless hard), completion tick the new row
        rb = GAITS[b]
        T, d, th, gait, blend = params[k_end]
        assert (T, d, th, blend) == (rb.period_s, rb.duty, rb.offsets, 1.0)
        assert gait is a
        T, d, th, gait, blend = params[-1]
        assert (T, d, th, gait) == (rb.period_s, rb.duty, rb.offsets, b)
        if method is not TransitionMethod.hard:
            ra = GAITS[a]
            assert params[k0][:3] == (ra.period_s, ra.duty, ra.offsets)


def kappa_ticks(method, a, b, omega=0.0, vx_of_tick=None) -> int:
    sched, _, k0, _ = run_transition(method, a, b, omega=omega, vx_of_tick=vx_of_tick)
    rec = sched.transitions[-1]
    assert rec.t_start == pytest.approx(k0 * DT)
    return round((rec.t_end - rec.t_start) / DT)


def test_durations_by_hand():
    bio, arb = TransitionMethod.bio, TransitionMethod.arbitrary
    # bio trot->run at Ω* = 0.5: C = (1 − 0.5)·2 = 1, D = ((200 + 150)/2)·1 = 175 ticks
    assert kappa_ticks(bio, Gait.trot, Gait.run, omega=0.5) == 175
    # bio run->trot at Ω* = 0.8 (> 0.74, no eq 4.7 jump): C = 0.2·2 = 0.4, D = 175·0.4 = 70
    assert kappa_ticks(bio, Gait.run, Gait.trot, omega=0.8) == 70
    # bio bound->pronk (not ladder gaits) at Ω* = 0.25: C = 1.5, D = ((200 + 250)/2)·1.5 = 337.5 -> 338
    assert kappa_ticks(bio, Gait.bound, Gait.pronk, omega=0.25) == 338
    # bio at Ω* ≥ Ω_crit: C clamps at 0 and D at 1 tick
    assert kappa_ticks(bio, Gait.bound, Gait.pronk, omega=1.2) == 1
    # arbitrary trot->run at Ω = 0.25: C = e^-0.5 = 0.60653, D = 175·0.60653 = 106.143;
    # δ = 1 + (0.3/0.4)^-2 = 1 + 1.7778 = 2.7778 -> 106.143/2.7778 = 38.21 -> 39 ticks
    assert kappa_ticks(arb, Gait.trot, Gait.run, omega=0.25) == 39
    # ... and back: δ = 1 + (0.3/0.4)^2 = 1.5625 -> 106.143/1.5625 = 67.93 -> 68 ticks (slower, §5.2.2)
    assert kappa_ticks(arb, Gait.run, Gait.trot, omega=0.25) == 68
    # arbitrary at Ω = 2.5: C = e^-5 = 0.0067, D = 1.18 ticks, δ(pronk->hop) = 1 + (0.5/0.3)² = 3.78 -> 1 tick
    assert kappa_ticks(arb, Gait.pronk, Gait.hop, omega=2.5) == 1
    # hard: 0 ticks; linear: one mean period, whatever Ω: (200 + 150)/2 = 175
    assert kappa_ticks(TransitionMethod.hard, Gait.trot, Gait.run, omega=0.5) == 0
    assert kappa_ticks(TransitionMethod.linear, Gait.trot, Gait.run, omega=0.5) == 175
    assert kappa_ticks(TransitionMethod.linear, Gait.stand, Gait.amble_ch4, omega=0.9) == 375


def test_eq_4_7_speeds_up_transitions():
    bio = TransitionMethod.bio
    k0 = 3  # request tick in run_transition
    base = kappa_ticks(bio, Gait.trot, Gait.run, omega=0.5)
    assert base == 175

    # Ω sweeps from 0.5 past trot's upper bound into run's range during the transition
    def ramp(k):
        return speed_for(min(0.5 + 0.005 * max(k - k0, 0), 0.95))

    fast = kappa_ticks(bio, Gait.trot, Gait.run, omega=0.5, vx_of_tick=ramp)
    assert fast < base
    # Ω = 0.74 reached 48 ticks after the request; from there n jumps to
    # 1 + (Ω − 0.74)/(1 − 0.74)·175, which reaches 175 (w2 = 1) when Ω ≈ 0.9985 > 0.95:
    # so by the ramp's end (tick 90) n ≈ 1 + 0.2104/0.26·175 = 142.6 and 1/tick after: ~123 ticks
    assert 110 <= fast <= 130

    # Ω = 1.0 (run's upper bound) right after the request: n = 1 + 1·175 ≥ D on the next tick
    def jump(k):
        return speed_for(0.5 if k <= k0 else 1.0)

    assert kappa_ticks(bio, Gait.trot, Gait.run, omega=0.5, vx_of_tick=jump) == 1

    # down-shift run->trot at Ω* = 0.8 (70 ticks), Ω dropping to trot's lower bound 0.1517:
    # n = 1 + (0.74 − 0.1517)/(0.74 − 0.1517)·70 = 71 ≥ 70 -> done the tick after the request
    def drop(k):
        return speed_for(0.8 if k <= k0 else 0.1517)

    assert kappa_ticks(bio, Gait.run, Gait.trot, omega=0.8, vx_of_tick=drop) == 1

    # stand->trot is not adjacent on the ladder: no bounds for eq 4.7, 1 tick per tick
    steady = kappa_ticks(bio, Gait.stand, Gait.trot, omega=0.1)
    swept = kappa_ticks(
        bio, Gait.stand, Gait.trot, omega=0.1, vx_of_tick=lambda k: speed_for(0.1 if k <= k0 else 0.9)
    )
    # C = 0.9·2 = 1.8, D = ((250 + 200)/2)·1.8 = 405
    assert steady == swept == 405


def test_retarget_mid_transition_is_continuous():
    sched = GaitScheduler(config(), FEET0, Gait.trot)
    periods, duties = [], []
    for k in range(2000):
        gait = Gait.run if k < 100 else Gait.bound
        r = sched.update(VelocityCommand(gait=gait), state())
        periods.append(r.period_s)
        duties.append(r.duty)
        if k == 100:
            assert r.kappa and r.target_gait is Gait.bound
        if k > 100 and not r.kappa:
            break
    # bio at Ω = 0: trot->run runs 350 ticks; at tick 100 w2 = 97/350 < 0.5 so the new
    # transition is labelled trot->bound and starts from the blended period
    assert [(t.from_gait, t.to_gait) for t in sched.transitions] == [(Gait.trot, Gait.bound)]
    assert sched.transitions[0].t_start == pytest.approx(100 * DT)
    steps = np.abs(np.diff(periods))
    assert steps.max() < 0.3 / 100  # no jump: ≤ |ΔT|/D per tick
    assert np.abs(np.diff(duties)).max() < 0.2 / 100
    assert (periods[-1], duties[-1]) == (0.4, 0.4)


def test_phase_offsets_shortest_way_vs_linear():
    # amble_ch4 FR offset 0.75 -> pronk 0.0: bio goes +0.25 (through 1 ≡ 0), linear goes −0.75
    expected = {
        TransitionMethod.bio: lambda w2: (0.75 + 0.25 * w2) % 1.0,
        TransitionMethod.arbitrary: lambda w2: (0.75 + 0.25 * w2) % 1.0,
        TransitionMethod.linear: lambda w2: 0.75 - 0.75 * w2,
    }
    for method, fn in expected.items():
        sched = GaitScheduler(config(method), FEET0, Gait.amble_ch4)
        seen_mid = False
        for _ in range(5000):
            r = sched.update(VelocityCommand(gait=Gait.pronk), state())
            if not r.kappa:
                break
            assert circ_dist(float(r.offsets[1]), fn(r.blend)) < 1e-9, (method, r.blend)
            assert 0.0 <= r.offsets[1] < 1.0
            seen_mid |= 0.4 < r.blend < 0.6
        assert seen_mid
