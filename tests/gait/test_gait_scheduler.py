"""Bio-inspired gait scheduler (thesis Ch. 4 §4.2.2, Ch. 5 §5.2.2): gait table, transitions,
Froude ladder, Raibert footholds, swing references and the β_L / β_G outputs.

Expected numbers are worked out by hand in the comments, not by calling the scheduler's code.
"""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from lta_control.gait.footholds import capture_gain, raibert_foothold
from lta_control.gait.gait_table import (
    FROUDE_BOUNDS,
    FROUDE_LADDER,
    GAITS,
    Gait,
    GaitError,
    select_froude_gait,
)
from lta_control.gait.scheduler import (
    GaitScheduler,
    PlanarBaseState,
    SchedulerConfig,
    TransitionMethod,
    VelocityCommand,
)

DT = 0.002
G = 9.81
LEG = 0.5  # max leg length, m (h of eq 4.2)
HIP = 0.42  # hip height, m (h of Ω_stab)
BASE_H = 0.42  # nominal base height, m
GROUND = 0.02
NOMINAL = ((0.32, 0.2), (0.32, -0.2), (-0.37, 0.2), (-0.37, -0.2))
FEET0 = np.array([[x, y, GROUND] for x, y in NOMINAL])
ALL_GAITS = tuple(Gait)


def config(method: TransitionMethod = TransitionMethod.bio, **kw) -> SchedulerConfig:
    return SchedulerConfig(
        dt=DT,
        max_leg_length=LEG,
        hip_height=HIP,
        nominal_base_height=BASE_H,
        nominal_feet=NOMINAL,
        ground_z=GROUND,
        method=method,
        **kw,
    )


def speed_for(omega: float) -> float:
    """v with v²/(g h) = Ω (eq 4.2)."""
    return math.sqrt(omega * G * LEG)


def state(
    vx: float = 0.0, x: float = 0.0, y: float = 0.0, yaw: float = 0.0, vy: float = 0.0
) -> PlanarBaseState:
    return PlanarBaseState((x, y, BASE_H), yaw, (vx, vy, 0.0), 0.0)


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


def circ_dist(a: float, b: float) -> float:
    d = (a - b) % 1.0
    return min(d, 1.0 - d)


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


# ----------------------------------------------------------------------------- footholds


def rot(yaw, x, y):
    c, s = math.cos(yaw), math.sin(yaw)
    return c * x - s * y, s * x + c * y


def test_foothold_nominal_at_rest():
    yaw = 0.7
    nx, ny = rot(yaw, 0.32, -0.2)
    f = raibert_foothold(1.0, -2.0, yaw, 0.32, -0.2, GROUND, 0, 0, 0, 0, 0, 0.3, capture_gain(BASE_H))
    assert f == pytest.approx((1.0 + nx, -2.0 + ny, GROUND), abs=1e-12)


def test_foothold_command_displacement_and_feedback():
    yaw, lead = 0.5, 0.3
    k = math.sqrt(BASE_H / G)  # 0.2069 s
    assert capture_gain(BASE_H, G) == pytest.approx(k)
    nx, ny = rot(yaw, 0.32, 0.2)
    vwx, vwy = rot(yaw, 0.4, -0.1)  # command 0.4, -0.1 m/s in the base-yaw frame
    # estimate == command: displacement = v·lead
    f = raibert_foothold(0.0, 0.0, yaw, 0.32, 0.2, GROUND, 0.4, -0.1, 0.0, vwx, vwy, lead, k)
    assert f == pytest.approx((nx + vwx * lead, ny + vwy * lead, GROUND), abs=1e-12)
    # moving 0.2 m/s faster than commanded along world x: step further along +x by k·0.2
    g = raibert_foothold(0.0, 0.0, yaw, 0.32, 0.2, GROUND, 0.4, -0.1, 0.0, vwx + 0.2, vwy, lead, k)
    assert g[0] - f[0] == pytest.approx(k * 0.2, abs=1e-12) and g[0] > f[0]
    assert g[1] == pytest.approx(f[1], abs=1e-12)
    # yaw command: hip rotated by ω·lead about the base: 0.5 rad/s·0.3 s = 0.15 rad
    h = raibert_foothold(0.0, 0.0, 0.0, 0.32, 0.2, GROUND, 0, 0, 0.5, 0, 0, lead, k)
    assert h[:2] == pytest.approx(rot(0.15, 0.32, 0.2), abs=1e-12)


def test_foothold_clipping_in_base_yaw_frame():
    yaw = math.pi / 2  # base x points along world y
    args = (0.0, 0.0, yaw, 0.32, 0.2, GROUND)
    # huge forward command: clipped to +0.3 m along base x = world +y
    f = raibert_foothold(*args, 10.0, 0.0, 0.0, *rot(yaw, 10.0, 0.0), 0.3, 0.2)
    n = rot(yaw, 0.32, 0.2)
    assert (f[0] - n[0], f[1] - n[1]) == pytest.approx(rot(yaw, 0.3, 0.0), abs=1e-12)
    # huge backward + left command: (−0.3, +0.2)
    f = raibert_foothold(*args, -10.0, 10.0, 0.0, *rot(yaw, -10.0, 10.0), 0.3, 0.2)
    assert (f[0] - n[0], f[1] - n[1]) == pytest.approx(rot(yaw, -0.3, 0.2), abs=1e-12)
    # terrain height clipped to ±0.1 m
    assert raibert_foothold(*args, 0, 0, 0, 0, 0, 0.3, 0.2, terrain_z=GROUND + 0.5)[2] == pytest.approx(
        GROUND + 0.1
    )
    assert raibert_foothold(*args, 0, 0, 0, 0, 0, 0.3, 0.2, terrain_z=GROUND - 0.04)[2] == pytest.approx(
        GROUND - 0.04
    )


def test_scheduler_foothold_lead_at_liftoff():
    # trot lift-off: lead = T((1 − d)(1 − 0) + d/2) = 0.4·0.75 = 0.3 s; v = 0.2 m/s -> +0.06 m
    sched = GaitScheduler(config(), FEET0, Gait.trot)
    r = sched.update(VelocityCommand(0.2, 0.0, 0.0, Gait.trot), state(0.2))
    assert r.liftoff.tolist() == [False, True, True, False]  # FR, RL start at φ = d
    for leg in (1, 2):
        assert r.foothold[leg] == pytest.approx([NOMINAL[leg][0] + 0.06, NOMINAL[leg][1], GROUND], abs=1e-12)
    for leg in (0, 3):
        assert r.foothold[leg] == pytest.approx(FEET0[leg])


# ----------------------------------------------------------------------------- swing


def test_swing_trajectory():
    v = 0.3
    sched = GaitScheduler(config(), FEET0, Gait.trot)
    cmd = VelocityCommand(v, 0.0, 0.0, Gait.trot)
    apex = 0.25 * BASE_H
    ps, vs, fh, cs, los, tds, sp = [], [], [], [], [], [], []
    prev_p = FEET0.copy()
    x = 0.0
    for _ in range(1000):
        r = sched.update(cmd, state(v, x=x))
        ps.append(r.p_ref.copy())
        vs.append(r.v_ref.copy())
        fh.append(r.foothold.copy())
        cs.append(r.c_ref.copy())
        los.append(r.liftoff.copy())
        tds.append(r.touchdown.copy())
        sp.append(r.swing_progress.copy())
        x += v * DT
    ps, vs, fh, cs, los, tds, sp = map(np.array, (ps, vs, fh, cs, los, tds, sp))
    assert np.all(ps[:, :, 2] >= GROUND - 1e-12)
    n_swings = 0
    for leg in range(4):
        lo_ticks = np.flatnonzero(los[:, leg])
        for k_lo in lo_ticks:
            after = np.flatnonzero(tds[k_lo:, leg])
            if not len(after):
                continue
            k_td = k_lo + after[0]
            n_swings += 1
            before = ps[k_lo - 1, leg] if k_lo else prev_p[leg]
            assert np.array_equal(ps[k_lo, leg], before)  # starts at the lift-off point
            # lands on the (last) foothold, and the last swing reference is within 1 mm of it
            assert np.array_equal(ps[k_td, leg], fh[k_td - 1, leg])
            assert np.linalg.norm(ps[k_td - 1, leg] - fh[k_td - 1, leg]) < 1e-3
            assert fh[k_td - 1, leg][2] == pytest.approx(GROUND)
            # held in stance after touchdown, until the next lift-off
            later = lo_ticks[lo_ticks > k_lo]
            k_next = later[0] if len(later) else len(ps)
            assert cs[k_td:k_next, leg].all()
            assert np.all(ps[k_td:k_next, leg] == ps[k_td, leg])
            assert np.all(vs[k_td:k_next, leg] == 0.0)
            seg = slice(k_lo, k_td)
            assert not cs[seg, leg].any()
            z = ps[seg, leg, 2]
            assert z.max() == pytest.approx(GROUND + apex, abs=2e-4)
            mid = k_lo + int(np.argmin(np.abs(sp[seg, leg] - 0.5)))
            assert ps[mid, leg, 2] == pytest.approx(GROUND + apex, abs=2e-4)
            # v_ref = d p_ref / dt (the target is steady at constant velocity): central differences
            fd = (ps[k_lo + 2 : k_td, leg] - ps[k_lo : k_td - 2, leg]) / (2 * DT)
            assert np.abs(fd - vs[k_lo + 1 : k_td - 1, leg]).max() < 0.02
    assert n_swings >= 8
    # stride length: v·T = 0.3·0.4 = 0.12 m between successive touchdowns of a leg
    leg = 1
    td_ticks = np.flatnonzero(tds[:, leg])
    steps = np.diff(ps[td_ticks, leg, 0])
    assert steps == pytest.approx(0.12, abs=1e-3)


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
