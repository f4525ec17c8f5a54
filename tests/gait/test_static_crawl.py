"""Static crawl planner (thesis §3.2.2, Fig 3.3): one foot at a time, CoM inside the triangle first."""

from __future__ import annotations

import itertools
from dataclasses import replace

import numpy as np
import pytest

from lta_control.gait.static_crawl import CRAWL_SEQUENCE, CrawlConfig, CrawlReference, StaticCrawl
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


def make(config: CrawlConfig | None = None, base_xy=(0.0, 0.0), yaw: float = 0.0) -> StaticCrawl:
    base = np.array(base_xy, dtype=float)
    nominal = {k: v[:2] - base for k, v in FEET.items()}
    if yaw:
        c, s = np.cos(-yaw), np.sin(-yaw)
        nominal = {k: np.array([[c, -s], [s, c]]) @ v for k, v in nominal.items()}
    return StaticCrawl(
        feet={k: v.copy() for k, v in FEET.items()},
        nominal=nominal,
        base_xy=base,
        base_yaw=yaw,
        config=config or CrawlConfig(),
    )


def run(crawl: StaticCrawl, legs: int, v=(0.0, 0.0), yaw_rate=0.0, contact=None, max_ticks=20000):
    """Step until ``legs`` touchdowns; the CoM tracks its target perfectly (one tick late).

    Returns [(ref, feet snapshot before the tick)].
    """
    com = np.mean([f[:2] for f in crawl.feet.values()], axis=0)
    out: list[tuple[CrawlReference, dict[str, np.ndarray]]] = []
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
    hist = run(crawl, 8)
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


@pytest.mark.parametrize(("v", "yaw_rate"), [((0.0, 0.0), 0.0), ((0.08, 0.0), 0.0), ((0.03, -0.04), 0.15)])
def test_com_target_inside_support_triangle_during_swing(v, yaw_rate):
    crawl = make()
    margin = crawl.config.com_margin
    hist = run(crawl, 8, v=v, yaw_rate=yaw_rate)
    n = 0
    for ref, feet in hist:
        if ref.phase != "swing":
            continue
        tri = np.array([feet[k][:2] for k in ref.stance])
        assert signed_margin(ref.com_target_xy, tri) >= margin - 1e-6
        n += 1
    assert n > 1000


def test_shift_moves_com_smoothly_to_its_goal_before_lift_off():
    crawl = make()
    hist = run(crawl, 1)
    shift = [ref.com_target_xy for ref, _ in hist if ref.phase == "shift"]
    first_swing = next(ref for ref, _ in hist if ref.phase == "swing")
    # Minimum-jerk: starts at the current CoM, ends at the swing's CoM target, no overshoot.
    centroid = np.mean([f[:2] for f in FEET.values()], axis=0)
    assert np.allclose(shift[0], centroid, atol=1e-12)
    goal = first_swing.com_target_xy
    d = np.linalg.norm(np.array(shift) - centroid, axis=1)
    assert np.all(np.diff(d) >= -1e-12) and d[-1] <= np.linalg.norm(goal - centroid) + 1e-12
    assert np.linalg.norm(shift[-1] - goal) < 1e-4
    cfg = crawl.config
    T = max(cfg.shift_s, float(np.linalg.norm(goal - centroid)) / cfg.shift_speed)
    assert len(shift) == pytest.approx(T / DT, abs=1)


def test_swing_apex_is_step_height_and_foot_lands_at_start_height():
    crawl = make()
    h = crawl.config.step_height
    for group in swings(run(crawl, 4, v=(0.06, 0.0))):
        ref0, feet0 = group[0]
        z0 = feet0[ref0.swing_foot][2]
        z = np.array([ref.swing_target[2] for ref, _ in group])
        assert z.max() - z0 == pytest.approx(h, abs=1e-6)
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


def test_zero_velocity_feet_land_where_they_started():
    crawl = make()
    run(crawl, 8)
    for k in FOOT_ORDER:
        assert np.allclose(crawl.feet[k], FEET[k], atol=1e-9), k
    assert np.allclose(crawl.base_xy, 0.0) and crawl.base_yaw == 0.0


def test_forward_velocity_advances_the_feet():
    crawl = make()
    hist = run(crawl, 4, v=(0.05, 0.0))
    for k in FOOT_ORDER:
        dx = crawl.feet[k][0] - FEET[k][0]
        assert dx > 0.05, (k, dx)
        assert abs(crawl.feet[k][1] - FEET[k][1]) < 1e-9
    t = len(hist) * DT
    assert crawl.base_xy[0] == pytest.approx(0.05 * t, rel=1e-9)


def test_speed_and_yaw_rate_are_capped():
    cfg = CrawlConfig()
    crawl = make(cfg)
    for _ in range(100):
        crawl.step(DT, np.array([3.0, 4.0]), 0.0, np.zeros(2))
    assert np.linalg.norm(crawl.base_xy) == pytest.approx(cfg.max_speed * 100 * DT, rel=1e-9)
    assert np.allclose(crawl.base_xy / np.linalg.norm(crawl.base_xy), [0.6, 0.8])
    for _ in range(100):
        crawl.step(DT, np.zeros(2), -5.0, np.zeros(2))
    assert crawl.base_yaw == pytest.approx(-cfg.max_yaw_rate * 100 * DT, rel=1e-9)


@pytest.mark.parametrize("max_step", [0.03, 0.05])
def test_max_step_caps_each_foot_displacement(max_step):
    cfg = replace(CrawlConfig(), max_step=max_step)
    crawl = make(cfg)
    for group in swings(run(crawl, 4, v=(0.08, 0.04))):
        ref0, feet0 = group[0]
        foot = ref0.swing_foot
        d = np.linalg.norm(group[-1][0].swing_target[:2] - feet0[foot][:2])
        assert d <= max_step + 1e-12
        assert d == pytest.approx(max_step, abs=1e-9)  # the command asked for much more


def test_touchdown_probe_keeps_descending_without_contact():
    cfg = CrawlConfig()
    crawl = make(cfg)
    hist = run(crawl, 1, contact=False)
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
    cfg = CrawlConfig()
    crawl = make(cfg)
    group = swings(run(crawl, 1, contact=contact))[0]
    ref0, feet0 = group[0]
    assert len(group) == pytest.approx(cfg.swing_s / DT, abs=1)
    last = group[-1][0]
    assert last.touchdown and last.swing_target[2] == pytest.approx(feet0[ref0.swing_foot][2], abs=1e-12)
    assert crawl.at_leg_boundary()
