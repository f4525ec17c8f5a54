"""Raibert footholds and swing references of the bio-inspired gait scheduler (thesis Ch. 5):
capture-point feedback, clipping in the base-yaw frame, the lead at lift-off, and the
minimum-jerk swing with its apex, touchdown and stance hold.

Expected numbers are worked out by hand in the comments, not by calling the scheduler's code.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from gait_scheduler_helpers import BASE_H, DT, FEET0, GROUND, NOMINAL, G, config, state

from lta_control.gait.footholds import capture_gain, raibert_foothold
from lta_control.gait.gait_table import Gait
from lta_control.gait.scheduler import GaitScheduler, VelocityCommand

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
