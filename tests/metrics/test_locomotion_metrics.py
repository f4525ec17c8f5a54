"""Biomechanics gait metrics (lta_control.metrics) on hand-computed cases.

Expected numbers are worked out from the thesis formulas by hand in the comments, not by
calling the function under test.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from lta_control.metrics.contact_error import contact_error_avg
from lta_control.metrics.cost_of_transport import cot_ch4, cot_ch5
from lta_control.metrics.external_work import ExternalWork, rigid_body_energy
from lta_control.metrics.froude import froude, froude_stab
from lta_control.metrics.locomotion_metrics import (
    SUMMARY_KEYS,
    LocomotionMetrics,
    LocomotionMetricsConfig,
)
from lta_control.metrics.stride import StrideTimer
from lta_control.metrics.torque_saturation import torque_saturation

TAU = np.array([2.0, -1.0, 0.5])  # N m
DQ = np.array([3.0, 4.0, -10.0])  # rad/s
T, F = True, False


# --- Froude ------------------------------------------------------------------------------
def test_froude_hand_cases():
    assert froude(2.0, 0.4, g=10.0) == pytest.approx(1.0)  # 4 / (10 * 0.4)
    assert froude(-2.0, 0.4, g=10.0) == pytest.approx(1.0)  # v is squared
    assert froude(1.0, 0.5) == pytest.approx(0.2038735983690112, rel=1e-12)  # 1 / 4.905
    assert froude_stab(0.3, 2.5, 9.81) == pytest.approx(5.232, rel=1e-12)  # 9.81 / (0.3 * 6.25)
    with pytest.raises(ValueError, match="h must be"):
        froude(1.0, 0.0)
    with pytest.raises(ValueError, match="f must be"):
        froude_stab(0.3, 0.0)


# --- cost of transport -------------------------------------------------------------------
def test_cot_ch5_known_case_clips_each_joint():
    # τq̇ = 6, -4, -5 ; 0.3τ² = 1.2, 0.3, 0.075 ; sums 7.2, -3.7, -4.925 -> clipped 7.2, 0, 0
    # CoT = 7.2 / (10 kg * 10 m/s² * 0.5 m/s) = 0.144 (unclipped total would be negative)
    assert cot_ch5(TAU, DQ, mass=10.0, v_cmd_norm=0.5, g=10.0) == pytest.approx(0.144, rel=1e-12)
    # two joints: 7.2 and -3.7 -> 7.2 / (1 * 10 * 1) = 0.72, not (7.2 - 3.7) / 10 = 0.35
    assert cot_ch5(TAU[:2], DQ[:2], 1.0, 1.0, 10.0) == pytest.approx(0.72, rel=1e-12)


def test_cot_ch5_joule_term_costs_static_torque():
    # holding 2 N m at rest: τq̇ = 0, 0.3 τ² = 1.2 W -> 1.2 / (1 * 10 * 1) = 0.12
    assert cot_ch5(np.array([2.0]), np.array([0.0]), 1.0, 1.0, 10.0) == pytest.approx(0.12, rel=1e-12)
    assert cot_ch4(np.array([2.0]), np.array([0.0]), 1.0, 1.0, 10.0) == 0.0


@pytest.mark.parametrize("v", [0.0, 1e-9, -0.0])
def test_cot_is_nan_without_speed(v):
    assert math.isnan(cot_ch5(TAU, DQ, 10.0, v, 10.0))
    assert math.isnan(cot_ch4(TAU, DQ, 10.0, v, 10.0))


def test_cot_ch4_signed_power():
    # Σ τθ̇ = 6 - 4 - 5 = -3 W -> -3 / (10 * 10 * 0.5) = -0.06 ; |v| is used
    assert cot_ch4(TAU, DQ, 10.0, 0.5, 10.0) == pytest.approx(-0.06, rel=1e-12)
    assert cot_ch4(TAU, DQ, 10.0, -0.5, 10.0) == pytest.approx(-0.06, rel=1e-12)
    with pytest.raises(ValueError, match="mass"):
        cot_ch4(TAU, DQ, 0.0, 0.5)


# --- torque saturation -------------------------------------------------------------------
def test_torque_saturation_known_vector():
    # |10/20| + |-20/40| + |5/10| + |0/5| = 1.5 ; / 4 = 0.375
    tau_lim = np.array([20.0, 40.0, 10.0, 5.0])
    assert torque_saturation(np.array([10.0, -20.0, 5.0, 0.0]), tau_lim) == pytest.approx(0.375)
    assert torque_saturation(np.array([30.0]), np.array([20.0])) == pytest.approx(1.5)  # not clipped
    with pytest.raises(ValueError, match=r"bad joints \[1\]"):
        torque_saturation(np.zeros(2), np.array([1.0, 0.0]))
    with pytest.raises(ValueError, match="joint counts differ"):
        torque_saturation(np.zeros(3), tau_lim)


# --- contact error -----------------------------------------------------------------------
@pytest.mark.parametrize("k", range(5))
def test_contact_error_counts_mismatched_feet(k):
    c_ref = np.array([T, T, F, F])
    c_meas = c_ref.copy()
    c_meas[:k] = ~c_meas[:k]
    assert contact_error_avg(c_ref, c_meas) == k / 4


# --- energy and external work ------------------------------------------------------------
def test_rigid_body_energy_includes_lateral_and_angular_motion():
    inertia = np.array([[0.1, 0.0, 0.05], [0.0, 0.2, 0.0], [0.05, 0.0, 0.3]])  # kg m²
    e_k, e_p = rigid_body_energy(2.0, np.array([1.0, 2.0, 2.0]), np.array([1.0, 0.0, 2.0]), inertia, 0.5)
    # ½·2·9 = 9 J ; ωᵀIω = 0.1·1 + 0.3·4 + 2·0.05·1·2 = 1.5 -> 0.75 J ; E_p = 2·9.81·0.5 = 9.81 J
    assert e_k == pytest.approx(9.75, rel=1e-12)
    assert e_p == pytest.approx(9.81, rel=1e-12)


def test_external_work_of_a_lossless_ball_is_zero():
    m, g, dt = 1.5, 9.81, 0.002
    v0 = np.array([0.4, -0.2, 3.0])  # m/s, thrown up and sideways
    ew = ExternalWork()
    inertia = np.diag([0.01, 0.01, 0.01])
    omega = np.array([0.0, 2.0, 0.0])  # constant spin: constant rotational energy
    for i in range(300):  # 0.6 s, up and back down
        t = i * dt
        v = v0 + np.array([0.0, 0.0, -g * t])
        z = 0.3 + v0[2] * t - 0.5 * g * t * t
        ew.update(*rigid_body_energy(m, v, omega, inertia, z, g))
    # (the literal Σ(ΔE_k - ΔE_p) would be -2 ΔE_p ≈ 2·1.5·9.81·0.2 J here, not 0)
    assert ew.close_cycle() == pytest.approx(0.0, abs=1e-9)


def test_external_work_counts_the_loss_of_a_bounce():
    # 1 kg dropped from 1 m (E = 9.81 J), restitution 0.5 keeps 0.25 of the kinetic energy
    # (E = 2.4525 J): W_ext = 9.81 - 2.4525 = 7.3575 J
    m, g, e, dt = 1.0, 9.81, 0.5, 0.001
    t_hit = math.sqrt(2.0 / g)
    v_up = e * g * t_hit
    ew = ExternalWork()
    for i in range(700):  # the ball is back on the ground at t_hit + 2 v_up / g ≈ 0.90 s
        t = i * dt
        if t < t_hit:
            v, z = -g * t, 1.0 - 0.5 * g * t * t
        else:
            s = t - t_hit
            v, z = v_up - g * s, v_up * s - 0.5 * g * s * s
        ew.update(0.5 * m * v * v, m * g * z)
    assert ew.close_cycle() == pytest.approx(7.3575, abs=1e-9)


def test_external_work_counts_injection_and_absorption_and_shares_boundaries():
    ew = ExternalWork()
    for e in (10.0, 15.0, 10.0):  # +5 J then -5 J: Σ|ΔE| = 10 J, net change 0
        ew.update(e, 0.0)
    assert ew.close_cycle() == pytest.approx(10.0)
    ew.update(0.0, 12.0)  # the step 10 -> 12 J belongs to the new cycle
    assert ew.close_cycle() == pytest.approx(2.0)
    assert ew.cycles == 2 and ew.last_cycle_j == pytest.approx(2.0)


# --- stride ------------------------------------------------------------------------------
def _trot_contacts(tick: int) -> list[bool]:
    """Trot, 200-tick period, duty 0.5, phase offsets 0, 0.5, 0.5, 0."""
    return [((tick + off) % 200) < 100 for off in (0, 100, 100, 0)]


def test_stride_cv_of_a_periodic_schedule_is_zero():
    st = StrideTimer()
    for tick in range(2100):  # 500 Hz, 0.4 s period
        st.update(tick * 0.002, _trot_contacts(tick))
    # legs 0/3 start in stance (not a touchdown): touchdowns at ticks 200, 400, ..., 2000;
    # legs 1/2 at ticks 100, 300, ..., 1900 -> 10 touchdowns, 9 strides of 0.4 s per leg
    assert st.touchdowns == (10, 10, 10, 10) and st.counts == (9, 9, 9, 9)
    np.testing.assert_allclose(st.durations(0), 0.4, rtol=1e-12)
    assert st.cv == pytest.approx(0.0, abs=1e-12)
    assert st.cv_run == pytest.approx(0.0, abs=1e-12)


def _feed_schedule(st: StrideTimer, touchdowns: list[list[float]], stance: float = 0.1) -> None:
    """Feed contact states at every touchdown/liftoff instant of the per-leg schedules."""
    events = sorted({0.0} | {x for leg in touchdowns for td in leg for x in (td, td + stance)})
    for t in events:
        st.update(t, [any(td <= t < td + stance for td in leg) for leg in touchdowns])


def test_stride_cv_of_a_jittered_schedule():
    d = [
        [0.40, 0.42, 0.38, 0.41, 0.39],
        [0.50, 0.45, 0.55, 0.52],
        [0.30, 0.30, 0.33],
        [0.60],  # one stride: below min_strides, left out
    ]
    tds = [list(0.05 + np.concatenate(([0.0], np.cumsum(x)))) for x in d]
    st = StrideTimer(window=10)
    _feed_schedule(st, tds)
    assert st.counts == (5, 4, 3, 1) and st.count == 13
    expected = np.mean([np.std(x) / np.mean(x) for x in d[:3]])
    assert st.cv == pytest.approx(expected, rel=1e-9)
    assert st.cv_run == pytest.approx(expected, rel=1e-9)


def test_stride_window_keeps_the_last_strides():
    d = [0.2, 0.9, 0.40, 0.42, 0.38, 0.41]
    tds = list(0.05 + np.concatenate(([0.0], np.cumsum(d))))
    st = StrideTimer(n_legs=1, window=4)
    _feed_schedule(st, [tds])
    np.testing.assert_allclose(st.durations(0), d[-4:], rtol=1e-9)
    assert st.cv == pytest.approx(np.std(d[-4:]) / np.mean(d[-4:]), rel=1e-9)
    assert st.cv_run == pytest.approx(np.std(d) / np.mean(d), rel=1e-9)


def test_stride_needs_two_touchdowns_and_ignores_initial_contact():
    st = StrideTimer(n_legs=2)
    st.update(0.0, [T, F])  # leg 0 already down: unknown touchdown time
    st.update(0.1, [F, T])  # leg 1 touchdown #1
    st.update(0.2, [T, F])  # leg 0 touchdown #1
    assert st.touchdowns == (1, 1) and st.count == 0 and math.isnan(st.cv)
    st.update(0.5, [F, T])  # leg 1 touchdown #2 -> stride 0.4 s
    assert st.counts == (0, 1)


# --- the online aggregator ---------------------------------------------------------------
def _metrics(window: int = 100, tau_lim=(4.0, 2.0, 1.0)) -> LocomotionMetrics:
    cfg = LocomotionMetricsConfig(
        mass_kg=10.0, tau_lim=np.array(tau_lim), max_leg_length_m=0.5, window_ticks=window, g=10.0
    )
    return LocomotionMetrics(cfg)


def _tick(lm, t=0.0, tau=TAU, dq=DQ, v_cmd=(0.3, 0.4, 0.7), v_base=(0.6, 0.8, 0.2), c_meas=(T, F, F, T),
          e=0.0, cycle_start=False):  # fmt: skip
    lm.update(t, np.asarray(tau), np.asarray(dq), np.asarray(v_cmd), np.asarray(v_base),
              np.array([T, T, F, F]), np.array(c_meas), e, 0.0, cycle_start)  # fmt: skip


def test_aggregator_one_tick_hand_case():
    lm = _metrics()
    _tick(lm)
    s = lm.summary()
    assert tuple(s) == SUMMARY_KEYS
    assert s["cot_mean"] == pytest.approx(0.144)  # 7.2 W / (10·10·hypot(0.3, 0.4)); wz ignored
    assert s["cot_ch4_mean"] == pytest.approx(-0.03)  # -3 W / (10·10·hypot(0.6, 0.8))
    assert s["froude_mean"] == pytest.approx(0.2)  # 1² / (10·0.5); vz ignored
    assert s["tau_pct_mean"] == pytest.approx(0.5)  # (2/4 + 1/2 + 0.5/1) / 3
    assert s["c_err_avg_mean"] == pytest.approx(0.5)  # feet 1 and 3 mismatch
    assert math.isnan(s["w_ext_mean"]) and math.isnan(s["stride_cv"])
    assert lm.summary("run") == pytest.approx(s, nan_ok=True)
    with pytest.raises(ValueError, match="'window' or 'run'"):
        lm.summary("all")  # type: ignore[arg-type]


def test_aggregator_cot_mean_skips_zero_command_ticks():
    lm = _metrics()
    _tick(lm, v_cmd=(0.0, 0.0, 0.5))  # turning on the spot: CoT undefined
    _tick(lm, v_cmd=(0.0, 1.0, 0.0))  # 7.2 / (10·10·1) = 0.072
    assert lm.cot_mean == pytest.approx(0.072)
    assert lm.summary("run")["cot_mean"] == pytest.approx(0.072)


def test_aggregator_window_forgets_old_samples():
    lm = _metrics(window=5, tau_lim=(2.0, 1.0, 0.5))  # TAU -> τ% = (1 + 1 + 1) / 3 = 1
    for _ in range(5):
        _tick(lm)
    for _ in range(2):
        _tick(lm, tau=TAU / 4)  # τ% = 0.25
    assert lm.tau_pct_mean == pytest.approx((3 * 1.0 + 2 * 0.25) / 5)  # 0.7
    assert lm.summary("run")["tau_pct_mean"] == pytest.approx((5 + 2 * 0.25) / 7)
    for _ in range(3):
        _tick(lm, tau=TAU / 4)
    assert lm.tau_pct_mean == pytest.approx(0.25)  # the five τ% = 1 ticks have left
    assert lm.ticks == 10


def test_aggregator_external_work_per_completed_cycle():
    lm = _metrics(window=6)
    # 100 J before the first cycle start: partial cycle, discarded (and its step 100 -> 5).
    energies = [(100.0, F), (5.0, T), (6.0, F), (4.0, F), (5.0, T), (8.0, F), (5.0, T)]
    for e, cs in energies:
        _tick(lm, e=e, cycle_start=cs)
    # cycle 1: |1| + |-2| + |1| = 4 J ; cycle 2: |3| + |-3| = 6 J
    assert lm.cycles == 2 and lm.last_w_ext_j == pytest.approx(6.0)
    assert lm.w_ext_mean == pytest.approx(5.0)
    for _ in range(4):  # cycle 1 closed 6 ticks ago -> out of the window
        _tick(lm, e=5.0)
    assert lm.w_ext_mean == pytest.approx(6.0)
    assert lm.summary("run")["w_ext_mean"] == pytest.approx(5.0)


def test_aggregator_matches_the_stateless_functions():
    rng = np.random.default_rng(3)
    n, ticks = 18, 400
    tau_lim = rng.uniform(10.0, 40.0, n)
    lm = LocomotionMetrics(LocomotionMetricsConfig(12.0, tau_lim, 0.35, window_ticks=150))
    rows = []
    for k in range(ticks):
        tau, dq = rng.normal(0, 8, n), rng.normal(0, 3, n)
        v_cmd = rng.normal(0, 0.5, 3) * (k % 7 != 0)  # some zero commands
        v_base = rng.normal(0, 0.5, 3)
        c_ref, c_meas = rng.random(4) < 0.5, rng.random(4) < 0.5
        lm.update(k * 0.002, tau, dq, v_cmd, v_base, c_ref, c_meas, 1.0, 2.0, False)
        v_c, v = math.hypot(*v_cmd[:2]), math.hypot(*v_base[:2])
        rows.append([cot_ch5(tau, dq, 12.0, v_c), cot_ch4(tau, dq, 12.0, v),
                     torque_saturation(tau, tau_lim), contact_error_avg(c_ref, c_meas),
                     froude(v, 0.35)])  # fmt: skip
    rows = np.array(rows)
    keys = ("cot_mean", "cot_ch4_mean", "tau_pct_mean", "c_err_avg_mean", "froude_mean")
    win, run = lm.summary(), lm.summary("run")
    for j, key in enumerate(keys):
        assert win[key] == pytest.approx(np.nanmean(rows[-150:, j]), rel=1e-9), key
        assert run[key] == pytest.approx(np.nanmean(rows[:, j]), rel=1e-9), key


def test_aggregator_stride_cv_of_a_trot_is_zero():
    lm = _metrics()
    for tick in range(1000):
        _tick(lm, t=tick * 0.002, c_meas=_trot_contacts(tick))
    # touchdowns: legs 0/3 at ticks 200..800 (4, 3 strides), legs 1/2 at 100..900 (5, 4 strides)
    assert lm.strides == 14 and lm.stride_cv == pytest.approx(0.0, abs=1e-12)
