"""The static crawl from a stance an earlier strategy left (issue 31): a foot lifts only with
the CoM inside its triangle, a thin triangle is skipped for a safe foot, none safe holds."""

from __future__ import annotations

import re

import numpy as np

from lta_control.gait.static_crawl import CRAWL_SEQUENCE, CrawlConfig, StaticCrawl, min_triangle_depth
from lta_control.wbc.support_polygon import triangle_depth

DT = 0.002
NOMINAL = {
    "FL": np.array([0.32, 0.2]),
    "FR": np.array([0.32, -0.2]),
    "RL": np.array([-0.37, 0.2]),
    "RR": np.array([-0.37, -0.2]),
}


def crawl(feet_xy: dict[str, tuple[float, float]]) -> StaticCrawl:
    feet = {k: np.array([x, y, 0.04]) for k, (x, y) in feet_xy.items()}
    return StaticCrawl(feet=feet, nominal=NOMINAL, base_xy=np.zeros(2), base_yaw=0.0, config=CrawlConfig())


def test_triangle_depth_is_the_inradius() -> None:
    # a 3-4-5 right triangle has inradius (3 + 4 - 5) / 2 = 1
    assert triangle_depth(np.array([[0.0, 0.0], [3.0, 0.0], [0.0, 4.0]])) == 1.0
    assert triangle_depth(np.array([[0.0, 0.0], [1.0, 0.0], [2.0, 0.0]])) == 0.0


def test_a_foot_waits_while_the_com_it_is_given_is_not_inside_its_triangle() -> None:
    c = crawl({k: tuple(v) for k, v in NOMINAL.items()})
    com = np.zeros(2)  # a CoM that does not follow the shift (a body held back)
    ticks = 0
    while c.phase == "shift" and ticks < 2000:
        c.step(DT, np.zeros(2), 0.0, com)
        ticks += 1
    assert c.phase == "shift" and c.legs_done == 0  # never lifted
    assert re.fullmatch(r"CoM \d+ of 40 mm inside the triangle for RL", c.waiting) and c.waited_s > 2.0
    goal = c._com_goal  # the CoM then gets there: the foot lifts
    for _ in range(3):
        c.step(DT, np.zeros(2), 0.0, goal)
    assert c.phase == "swing" and c.waiting == ""


def test_a_thin_triangle_is_skipped_for_the_next_foot_whose_triangle_is_deep() -> None:
    # RR moved in under the body: lifting FL or FR would stand on a thin triangle
    stance = {k: tuple(v) for k, v in NOMINAL.items()} | {"RR": (-0.2, 0.1)}
    c = crawl(stance)
    c.leg_index = CRAWL_SEQUENCE.index("FL")  # FL is next
    need = min_triangle_depth(NOMINAL, c.config)
    thin = [k for k in CRAWL_SEQUENCE if triangle_depth(c.support_triangle(k)) < need]
    assert thin == ["FL", "FR"]
    c.step(DT, np.zeros(2), 0.0, np.array([-0.02, 0.0]))
    assert c.swing_foot == "RR" and c.blocked == ""  # the inboard foot steps first


def test_no_foot_safe_holds_on_four_feet_and_says_why() -> None:
    narrow = {"FL": (0.32, 0.03), "FR": (0.32, -0.03), "RL": (-0.37, 0.03), "RR": (-0.37, -0.03)}
    c = crawl(narrow)
    for _ in range(500):
        ref = c.step(DT, np.array([0.05, 0.0]), 0.0, np.zeros(2))
    assert c.phase == "shift" and c.feet_down and c.legs_done == 0
    assert ref.swing_foot is None and c.blocked.startswith("no foot can lift")
