"""Moving static crawl planner (TS4, walk --gait crawl; thesis §3.2.2, Fig 3.3): one foot at
a time, the CoM inside the support triangle (with a margin) for every swing, moving at the
command meanwhile."""

from __future__ import annotations

import itertools
from dataclasses import replace

import numpy as np
import pytest

from lta_control.gait.crawl_sway import SwayPhase, plan_sway
from lta_control.gait.moving_crawl import MovingCrawl, MovingCrawlConfig, MovingCrawlReference
from lta_control.gait.static_crawl import CRAWL_SEQUENCE
from lta_control.wbc.support_polygon import signed_margin
from robots.description import FOOT_ORDER

DT = 0.002
#: b1_z1 home stance (world, m): a 0.69 m x 0.40 m rectangle, base at the origin.
FEET = {
    "FL": np.array([0.32, 0.19875, 0.0399]),
    "FR": np.array([0.32, -0.19875, 0.0399]),
    "RL": np.array([-0.37, 0.19875, 0.0399]),
    "RR": np.array([-0.37, -0.19875, 0.0399]),
}


def make(config: MovingCrawlConfig | None = None, base_xy=(0.0, 0.0), yaw: float = 0.0) -> MovingCrawl:
    base = np.array(base_xy, dtype=float)
    nominal = {k: v[:2] - base for k, v in FEET.items()}
    if yaw:
        c, s = np.cos(-yaw), np.sin(-yaw)
        nominal = {k: np.array([[c, -s], [s, c]]) @ v for k, v in nominal.items()}
    return MovingCrawl(
        feet={k: v.copy() for k, v in FEET.items()},
        nominal=nominal,
        base_xy=base,
        base_yaw=yaw,
        config=config or MovingCrawlConfig(),
    )


def run(crawl: MovingCrawl, legs: int, v=(0.0, 0.0), yaw_rate=0.0, contact=None, max_ticks=20000):
    """Step until ``legs`` touchdowns; the CoM tracks its target perfectly (one tick late).

    Returns [(ref, feet snapshot before the tick)].
    """
    com = np.mean([f[:2] for f in crawl.feet.values()], axis=0)
    out: list[tuple[MovingCrawlReference, dict[str, np.ndarray]]] = []
    for _ in range(max_ticks):
        feet = {k: f.copy() for k, f in crawl.feet.items()}
        ref = crawl.step(DT, np.array(v, dtype=float), yaw_rate, com, contact)
        out.append((ref, feet))
        com = ref.com_target_xy.copy()
        if crawl.legs_done >= legs:
            return out
    raise AssertionError("crawl did not finish")


def swings(hist):
    """Split the history into per-swing lists of (ref, feet)."""
    groups: list[list] = []
    prev = "shift"
    for ref, feet in hist:
        if ref.phase == "swing":
            if prev != "swing":
                groups.append([])
            groups[-1].append((ref, feet))
        prev = ref.phase
    return groups


def test_leg_order_follows_crawl_sequence():
    crawl = make()
    hist = run(crawl, 8, v=(0.05, 0.0))
    order = [g[0][0].swing_foot for g in swings(hist)]
    assert order == list(CRAWL_SEQUENCE) * 2
    assert crawl.cycles_done == 2 and crawl.legs_done == 8
    # Lateral sequence: each hind foot is followed by the fore foot on its own side.
    for a, b in itertools.pairwise(order):
        if a[0] == "R":
            assert b == "F" + a[1], (a, b)


def test_only_one_foot_off_the_ground_at_a_time():
    hist = run(make(), 4, v=(0.05, 0.02))
    for ref, _ in hist:
        assert len(set(ref.stance)) == len(ref.stance)
        if ref.phase == "shift":
            assert ref.swing_foot is None and set(ref.stance) == set(FOOT_ORDER)
        else:
            assert ref.swing_foot not in ref.stance
            assert set(ref.stance) | {ref.swing_foot} == set(FOOT_ORDER) and len(ref.stance) == 3


@pytest.mark.parametrize(
    ("v", "yaw_rate"),
    [((0.01, 0.0), 0.0), ((0.08, 0.0), 0.0), ((0.15, 0.0), 0.0), ((0.18, 0.05), 0.0), ((0.03, -0.04), 0.15)],
)
def test_com_target_inside_support_triangle_during_swing(v, yaw_rate):
    """Static: every swing tick's CoM reference is com_margin inside the other three feet,
    and every shift tick's inside the four (the CoM moves all along, it never leaves)."""
    crawl = make()
    margin = crawl.config.com_margin
    hist = run(crawl, 8, v=v, yaw_rate=yaw_rate)
    n = 0
    for ref, feet in hist:
        support = np.array([feet[k][:2] for k in ref.stance])
        depth = signed_margin(ref.com_target_xy, support)
        if ref.phase == "swing":
            assert depth >= margin - 1e-6, (ref.swing_foot, depth)
            n += 1
        else:
            assert depth >= margin - 1e-6 or hist.index((ref, feet)) < 400  # the first shift starts at rest
    assert n > 8 * 0.9 * crawl.config.swing_s / DT


def test_com_keeps_moving_at_the_command_through_shifts_and_swings():
    """Overlap: the CoM is never parked. Its reference keeps (on average) the commanded
    speed through shifts and swings, and deviates from it by a few centimetres per second
    of sway (thesis Fig 3.3 stops it for each shift, which caps a crawl at step / cycle)."""
    v = np.array([0.15, 0.0])
    crawl = make()
    hist = run(crawl, 16, v=v)
    steady = hist[int(crawl.config.cycle_s / DT) :]  # after the first cycle from rest
    com = np.array([ref.com_target_xy for ref, _ in steady])
    t = len(steady) * DT
    assert (com[-1] - com[0]) / t == pytest.approx(v, abs=0.01)
    vel = np.array([ref.com_velocity_xy for ref, _ in steady])
    dev = np.linalg.norm(vel - v, axis=1)
    assert np.median(dev) < 0.05 and np.sqrt(np.mean(dev**2)) < 0.1
    # The feed-forward velocity is the reference's own rate of change.
    step = np.diff(com, axis=0) / DT
    moving = np.array([r.phase == "shift" or not r.touchdown for r, _ in steady[1:]])
    assert np.median(np.linalg.norm(step[moving] - vel[1:][moving], axis=1)) < 0.01


def test_sway_plan_keeps_the_margin_and_is_none_when_impossible():
    """The QP: each sample's CoM (path + offset) is margin inside its polygon; with room
    to spare it does not sway; a polygon smaller than the margin has no plan."""
    square = np.array([[0.3, 0.2], [-0.3, 0.2], [-0.3, -0.2], [0.3, -0.2]])
    tri = np.array([[0.3, 0.2], [0.3, -0.2], [-0.3, -0.2]])  # RL lifted: CoM to the right and front
    phases = [SwayPhase(0.3, square), SwayPhase(0.4, tri, lift_off=True), SwayPhase(0.3, square)]
    v = np.array([0.05, 0.0])
    plan = plan_sway(phases, np.zeros(2), v, np.zeros(2), np.zeros(2), 0.04)
    assert plan is not None
    assert plan.t[0] == 0.0 and plan.t[-1] == pytest.approx(1.0)
    for t, off in zip(plan.t[1:], plan.offset[1:], strict=True):
        p = v * t + off
        if 0.3 - 1e-9 <= t <= 0.7 + 1e-9:
            assert signed_margin(p, tri) >= 0.04 - 1e-6
        else:
            assert signed_margin(p, square) >= 0.04 - 1e-6
    assert np.max(np.abs(plan.offset)) > 0.01  # it had to sway into the triangle
    off, rate = plan.at(0.5)
    assert off.shape == (2,) and rate.shape == (2,)
    roomy = plan_sway([SwayPhase(1.0, square * 10)], np.zeros(2), v, np.zeros(2), np.zeros(2), 0.04)
    assert roomy is not None and np.allclose(roomy.offset, 0.0, atol=1e-6)
    tiny = square * 0.05
    assert plan_sway([SwayPhase(0.5, tiny)], np.zeros(2), v, np.zeros(2), np.zeros(2), 0.04) is None


def test_command_is_capped_and_a_cycle_fits_in_a_step():
    cfg = MovingCrawlConfig()
    crawl = make(cfg)
    v, wz = crawl.command(np.array([0.6, 0.8]), -5.0)  # sideways capped first, then |v|
    assert v[1] == pytest.approx(cfg.max_lateral_speed * cfg.max_speed / np.hypot(0.6, cfg.max_lateral_speed))
    assert np.linalg.norm(v) == pytest.approx(cfg.max_speed)
    assert wz == -cfg.max_yaw_rate
    v, _ = crawl.command(np.array([-1.0, -0.01]), 0.0)
    assert v == pytest.approx([-cfg.max_backward_speed, -0.01])
    v, wz = crawl.command(np.array([0.1, 0.02]), 0.05)  # inside every cap: unchanged
    assert v == pytest.approx([0.1, 0.02]) and wz == 0.05
    assert cfg.max_speed * cfg.cycle_s <= cfg.max_step  # the capped speed is walkable
    assert cfg.max_speed > 0.15
    assert 0.0 < cfg.max_lateral_speed < cfg.max_speed and 0.0 < cfg.max_backward_speed < cfg.max_speed


def test_followed_velocity_is_rate_limited_toward_the_capped_command():
    cfg = MovingCrawlConfig()
    crawl = make(cfg)
    com = np.mean([f[:2] for f in FEET.values()], axis=0)
    speeds = []
    for _ in range(1000):  # 2 s of a step command well past max_speed
        crawl.step(DT, np.array([1.0, 0.0]), 0.0, com)
        speeds.append(float(np.linalg.norm(crawl.velocity)))
    rate = np.diff(speeds) / DT
    assert speeds[0] == pytest.approx(cfg.max_accel * DT)
    assert np.all(rate <= cfg.max_accel + 1e-9)
    # reaches the cap after max_speed / max_accel = 1.6 s, then holds it
    k = int(np.ceil(cfg.max_speed / cfg.max_accel / DT))
    assert speeds[k - 2] < cfg.max_speed and speeds[-1] == pytest.approx(cfg.max_speed)
    for _ in range(round(0.5 / DT)):  # reversing: it slows at the same rate, through zero
        crawl.step(DT, np.array([-1.0, 0.0]), 0.0, com)
    assert crawl.velocity[0] == pytest.approx(cfg.max_speed - 0.5 * cfg.max_accel, abs=1e-6)


def test_swing_apex_is_step_height_and_foot_lands_at_start_height():
    crawl = make()
    h = crawl.config.step_height
    for group in swings(run(crawl, 4, v=(0.06, 0.0))):
        ref0, feet0 = group[0]
        z0 = feet0[ref0.swing_foot][2]
        z = np.array([ref.swing_target[2] for ref, _ in group])
        assert z.max() - z0 == pytest.approx(h, abs=1e-4)
        assert np.all(z >= z0 - 1e-12)
        last, _ = group[-1]
        assert last.touchdown
        assert sum(ref.touchdown for ref, _ in group) == 1
        assert last.swing_target[2] == pytest.approx(z0, abs=1e-12)
        assert np.allclose(last.swing_velocity, 0.0)
        assert len(group) == pytest.approx(crawl.config.swing_s / DT, abs=1)


def _rot(a: float) -> np.ndarray:
    return np.array([[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]])


def test_foot_lands_at_its_foothold():
    """Foothold: nominal offset around the base planned half a stance period after touchdown."""
    crawl = make()
    cfg = crawl.config
    v, wz = np.array([0.01, 0.005]), 0.01  # small enough that max_step never caps
    hist = run(crawl, 4, v=v, yaw_rate=wz)
    lead = cfg.swing_s + 0.5 * (cfg.cycle_s - cfg.swing_s)
    nominal = {k: f[:2] for k, f in FEET.items()}
    n = 0
    for i in range(1, len(hist)):
        ref, prev = hist[i][0], hist[i - 1][0]
        if ref.phase == "swing" and prev.phase == "shift":  # lift-off: foothold planned on the previous tick
            foot = ref.swing_foot
            goal = (
                prev.base_xy
                + _rot(prev.base_yaw) @ v * lead
                + _rot(prev.base_yaw + wz * lead) @ nominal[foot]
            )
            landing = next(r for r, _ in hist[i:] if r.touchdown)
            assert landing.swing_foot == foot
            assert np.linalg.norm(goal - FEET[foot][:2]) < cfg.max_step
            assert np.allclose(landing.swing_target[:2], goal, atol=1e-12)
            assert np.array_equal(landing.swing_target, crawl.feet[foot])
            assert landing.swing_target[2] == FEET[foot][2]
            n += 1
    assert n == 4


def test_zero_command_stands_still():
    """No command at the nominal stance: the crawl stands (no stepping in place)."""
    crawl = make()
    hist = [crawl.step(DT, np.zeros(2), 0.0, np.zeros(2)) for _ in range(1000)]
    assert all(r.swing_foot is None and r.phase == "shift" for r in hist)
    assert crawl.at_leg_boundary() and crawl.legs_done == 0
    assert all(np.allclose(r.com_velocity_xy, 0.0) for r in hist)


def test_after_stopping_the_feet_return_to_their_footholds_then_it_stands():
    crawl = make()
    run(crawl, 5, v=(0.1, 0.0))
    legs = crawl.legs_done
    com = crawl._com.copy()
    for _ in range(20000):
        ref = crawl.step(DT, np.zeros(2), 0.0, com)
        com = ref.com_target_xy
    assert legs < crawl.legs_done <= legs + 8 and crawl.at_leg_boundary()
    base = crawl.base_xy
    for k in FOOT_ORDER:
        assert np.linalg.norm(crawl.feet[k][:2] - (base + FEET[k][:2])) <= crawl.config.idle_tolerance, k


def test_forward_velocity_advances_the_feet():
    crawl = make()
    hist = run(crawl, 4, v=(0.05, 0.0))
    for k in FOOT_ORDER:
        dx = crawl.feet[k][0] - FEET[k][0]
        assert dx > 0.05, (k, dx)
        assert abs(crawl.feet[k][1] - FEET[k][1]) < 1e-9
    t = len(hist) * DT
    assert crawl.base_xy[0] == pytest.approx(0.05 * t, abs=0.05)


@pytest.mark.parametrize("max_step", [0.03, 0.05])
def test_max_step_caps_each_foot_displacement(max_step):
    cfg = replace(MovingCrawlConfig(), max_step=max_step)
    crawl = make(cfg)
    for group in swings(run(crawl, 4, v=(0.08, 0.04))):
        ref0, feet0 = group[0]
        foot = ref0.swing_foot
        d = np.linalg.norm(group[-1][0].swing_target[:2] - feet0[foot][:2])
        assert d <= max_step + 1e-12
        assert d == pytest.approx(max_step, abs=1e-9)  # the command asked for much more


def test_touchdown_probe_keeps_descending_without_contact():
    cfg = MovingCrawlConfig()
    crawl = make(cfg)
    hist = run(crawl, 1, v=(0.05, 0.0), contact=False)
    group = swings(hist)[0]
    ref0, feet0 = group[0]
    z0 = feet0[ref0.swing_foot][2]
    n_swing = round(cfg.swing_s / DT)
    probing = group[n_swing:]
    z = np.array([ref.swing_target[2] for ref, _ in probing])
    n_probe = cfg.probe_depth / (cfg.probe_speed * DT)
    assert len(probing) == pytest.approx(n_probe + 1, abs=2)  # 200 probe ticks, then the landing
    assert np.all(np.diff(z[:-1]) < 0.0)  # keeps descending
    assert all(np.allclose(ref.swing_velocity, [0, 0, -cfg.probe_speed]) for ref, _ in probing[:-1])
    last = probing[-1][0]
    assert last.touchdown
    assert z0 - cfg.probe_depth - cfg.probe_speed * DT - 1e-12 <= last.swing_target[2] <= z0 - cfg.probe_depth
    assert crawl.feet[last.swing_foot][2] == last.swing_target[2]  # the foot is down where it stopped


@pytest.mark.parametrize("contact", [True, None])
def test_touchdown_with_contact_is_immediate(contact):
    cfg = MovingCrawlConfig()
    crawl = make(cfg)
    group = swings(run(crawl, 1, v=(0.05, 0.0), contact=contact))[0]
    ref0, feet0 = group[0]
    assert len(group) == pytest.approx(cfg.swing_s / DT, abs=1)
    last = group[-1][0]
    assert last.touchdown and last.swing_target[2] == pytest.approx(feet0[ref0.swing_foot][2], abs=1e-12)
    assert crawl.at_leg_boundary()
