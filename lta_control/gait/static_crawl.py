"""Static crawl gait (thesis §3.2.2, Fig 3.3): one foot at a time, CoM first moved inside
the support triangle of the other three.

Pure planning, no solver: every tick :meth:`StaticCrawl.step` returns a
:class:`CrawlReference` (which foot swings, where it should be, where the CoM
should be) that a strategy turns into WBC tasks. Positions are world frame, m.
Feet keys follow ``robots.description.FOOT_ORDER`` (FL, FR, RL, RR).

Per leg: ``shift`` (4 feet down, CoM moves into the next support triangle, and the
foot lifts only once the CoM it is given is ``com_margin - liftoff_tolerance`` inside it:
a CoM that overshot its target, on a thin triangle, waits and says so in
:attr:`StaticCrawl.waiting`) → ``swing`` (foot lifts on a sine apex profile while moving to its
foothold) → next leg. Footholds: the nominal stance offset (base-yaw frame) around
the planned base position half a stance period after touchdown (a Raibert-like
choice that keeps each foot centred under its hip over its stance).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from lta_control.wbc.support_polygon import shift_target, signed_margin, triangle_depth

#: Lateral-sequence crawl: each swing foot's diagonal partner never swings next.
CRAWL_SEQUENCE: tuple[str, ...] = ("RL", "FL", "RR", "FR")


@dataclass(frozen=True)
class CrawlConfig:
    """Static crawl timing and geometry.

    shift_s: shortest CoM shift before a lift-off, s; longer shifts take distance / shift_speed (m/s).
    swing_s: swing duration, s. probe_speed, probe_depth: touchdown search below the planned foothold.
    com_margin: how deep inside the next support triangle the CoM goes before lift-off, m.
    step_height: swing apex above the stance height, m. max_speed: |v_xy| cap, m/s.
    max_yaw_rate: rad/s. max_step: cap on one foot's displacement per swing, m.
    """

    shift_s: float = 0.8
    shift_speed: float = 0.08
    swing_s: float = 0.7
    com_margin: float = 0.05
    probe_speed: float = 0.1
    probe_depth: float = 0.04
    step_height: float = 0.07
    max_speed: float = 0.08
    max_yaw_rate: float = 0.2
    max_step: float = 0.15
    # The foot lifts once the CoM is this close to com_margin inside its triangle, m: TS2b's
    # automatic steps lifted a foot on a timer with the CoM 24 of 50 mm inside a thin
    # triangle (a foot TS3 had moved), and the robot tipped over (bench/session_fuzz.py seed 13).
    liftoff_tolerance: float = 0.01
    # A triangle less deep than com_margin + this (its inradius, m) is too thin to lift a foot
    # from: the crawl holds on four feet and says so (the same session's triangle was 66 mm).
    triangle_reserve: float = 0.02
    # ... or than this fraction of the nominal stance's triangle depth (b1_z1 146 mm, go2_z1
    # 95): a rear foot that an interrupted turning crawl left under the body made the next
    # triangle thin, and the body tipped over its edge (session seed 28). The crawl then
    # lifts another foot first, one whose triangle is deep enough (the inboard one).
    min_triangle_fraction: float = 0.6

    @property
    def cycle_s(self) -> float:
        return 4.0 * (self.shift_s + self.swing_s)


@dataclass
class CrawlReference:
    """What the WBC should do this tick."""

    phase: str  # "shift" | "swing"
    swing_foot: str | None
    swing_target: np.ndarray | None  # (3,) world position of the swing foot this tick
    swing_velocity: np.ndarray | None
    stance: tuple[str, ...]
    com_target_xy: np.ndarray
    base_xy: np.ndarray  # planned base position (x, y), m
    base_yaw: float  # planned base heading, rad
    touchdown: bool = False  # True on the tick the swing foot lands


def min_triangle_depth(
    nominal: dict[str, np.ndarray], config: CrawlConfig, margin: float | None = None
) -> float:
    """The least depth (inradius, m) of a support triangle to lift a foot from: ``margin``
    (default ``config.com_margin``) + ``triangle_reserve``, or ``min_triangle_fraction`` of
    the nominal stance's shallowest triangle (``nominal``: foot (x, y) offsets), the larger."""
    pts = {k: np.asarray(v, dtype=float)[:2] for k, v in nominal.items()}
    nominal_depth = min(triangle_depth(np.array([p for j, p in pts.items() if j != k])) for k in pts)
    m = config.com_margin if margin is None else margin
    return max(m + config.triangle_reserve, config.min_triangle_fraction * nominal_depth)


def _smooth(s: float) -> float:
    """Minimum-jerk profile 0 -> 1 (zero velocity and acceleration at both ends)."""
    s = min(max(s, 0.0), 1.0)
    return s * s * s * (10.0 + s * (-15.0 + 6.0 * s))


def _rot2(yaw: float) -> np.ndarray:
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([[c, -s], [s, c]])


@dataclass
class StaticCrawl:
    """Crawl planner driven by a body velocity command.

    Args (constructor):
        feet: current world positions of the four feet {key: (3,)}.
        nominal: nominal foot offsets (x, y) from the base in the base-yaw frame.
        base_xy, base_yaw: current base position and heading.
    """

    feet: dict[str, np.ndarray]
    nominal: dict[str, np.ndarray]
    base_xy: np.ndarray
    base_yaw: float
    config: CrawlConfig = field(default_factory=CrawlConfig)
    leg_index: int = 0
    phase: str = "shift"
    t_phase: float = 0.0
    _start: np.ndarray | None = None
    _goal: np.ndarray | None = None
    _com_from: np.ndarray | None = None
    _com_goal: np.ndarray | None = None
    _shift_duration: float = 0.0
    _probe: float = 0.0
    cycles_done: int = 0
    legs_done: int = 0
    #: what the next lift-off waits on ("" when nothing): "CoM 24 of 40 mm inside the triangle for FL"
    waiting: str = ""
    #: how long the current lift-off has waited past its shift, s
    waited_s: float = 0.0
    #: why the next leg cannot start at all ("" when it can): its support triangle is too thin
    blocked: str = ""

    def __post_init__(self) -> None:
        self.feet = {k: np.array(v, dtype=float) for k, v in self.feet.items()}
        self.base_xy = np.array(self.base_xy, dtype=float)
        self.min_depth = min_triangle_depth(self.nominal, self.config)

    def _next_safe_foot(self) -> str | None:
        """The next foot in the sequence whose lifting leaves a deep enough triangle (the
        sequence moves on to it), or None if no foot's does."""
        for k in range(4):
            foot = CRAWL_SEQUENCE[(self.leg_index + k) % 4]
            if triangle_depth(self.support_triangle(foot)) >= self.min_depth:
                self.leg_index += k
                return foot
        return None

    @property
    def swing_foot(self) -> str:
        return CRAWL_SEQUENCE[self.leg_index % 4]

    def support_triangle(self, lifted: str) -> np.ndarray:
        return np.array([self.feet[k][:2] for k in self.feet if k != lifted])

    def at_leg_boundary(self) -> bool:
        """True between legs (all four feet down, about to shift): a safe place to stop."""
        return self.phase == "shift" and self.t_phase == 0.0

    @property
    def feet_down(self) -> bool:
        """All four feet on the ground (a CoM shift, not a swing): a safe place to abandon
        the crawl at once, e.g. when the operator asks for TS0."""
        return self.phase == "shift"

    def step(
        self,
        dt: float,
        v_cmd_xy: np.ndarray,
        yaw_rate: float,
        com_xy: np.ndarray,
        swing_contact: bool | None = None,
    ) -> CrawlReference:
        """Advance by dt (s) with body-frame velocity command (m/s) and yaw rate (rad/s).

        ``swing_contact``: the measured contact of the swinging foot, if known. At the
        end of the swing a foot that has not touched the ground keeps descending at
        ``probe_speed`` (up to ``probe_depth``) before it is declared down: a foot
        latched in the air would leave the robot on three legs while the WBC
        believes it stands on four.
        """
        cfg = self.config
        v = np.asarray(v_cmd_xy, dtype=float)
        speed = math.hypot(float(v[0]), float(v[1]))
        if speed > cfg.max_speed:
            v = v * (cfg.max_speed / speed)
        wz = min(max(float(yaw_rate), -cfg.max_yaw_rate), cfg.max_yaw_rate)
        self.base_xy = self.base_xy + _rot2(self.base_yaw) @ v * dt
        self.base_yaw += wz * dt
        foot = self.swing_foot
        stance_all = tuple(self.feet)
        touchdown = False
        if self.phase == "shift":
            if self.t_phase == 0.0:
                safe = self._next_safe_foot()
                if safe is None:  # too thin to step from: hold on four feet, say so
                    depth = triangle_depth(self.support_triangle(foot))
                    mm = f"{depth * 1e3:.0f} mm deep (needs {self.min_depth * 1e3:.0f})"
                    self.blocked = f"no foot can lift: the triangle for {foot} is {mm}"
                    return CrawlReference(
                        "shift",
                        None,
                        None,
                        None,
                        stance_all,
                        np.asarray(com_xy[:2], dtype=float).copy(),
                        self.base_xy.copy(),
                        self.base_yaw,
                    )
                self.blocked = ""
                foot = safe
                self._com_from = np.array(com_xy[:2], dtype=float)
                self._com_goal = shift_target(self._com_from, self.support_triangle(foot), cfg.com_margin)
                dist = float(np.linalg.norm(self._com_goal - self._com_from))
                self._shift_duration = max(cfg.shift_s, dist / cfg.shift_speed)
                self._probe = 0.0
            s = _smooth(self.t_phase / self._shift_duration)
            com = (1 - s) * self._com_from + s * self._com_goal
            self.t_phase += dt
            ref = CrawlReference(
                "shift", None, None, None, stance_all, com, self.base_xy.copy(), self.base_yaw
            )
            if self.t_phase >= self._shift_duration:
                need = cfg.com_margin - cfg.liftoff_tolerance
                depth = signed_margin(np.asarray(com_xy[:2], dtype=float), self.support_triangle(foot))
                if depth < need:  # not inside yet: hold the CoM target and wait
                    self.waited_s += dt
                    got = max(depth, 0.0) * 1e3
                    self.waiting = f"CoM {got:.0f} of {need * 1e3:.0f} mm inside the triangle for {foot}"
                    return ref
                self.waiting, self.waited_s = "", 0.0
                self.phase, self.t_phase = "swing", 0.0
                self._start = self.feet[foot].copy()
                self._goal = self._foothold(foot, v, wz)
            return ref
        assert self._start is not None and self._goal is not None
        self.t_phase += dt
        s = min(self.t_phase / cfg.swing_s, 1.0)
        sx = _smooth(s)
        p = self._start + (self._goal - self._start) * sx
        p[2] = (
            self._start[2] + (self._goal[2] - self._start[2]) * sx + cfg.step_height * math.sin(math.pi * s)
        )
        ds = 30.0 * s * s * (1.0 - s) ** 2 / cfg.swing_s
        vel = (self._goal - self._start) * ds
        vel[2] += cfg.step_height * math.pi * math.cos(math.pi * s) / cfg.swing_s
        stance = tuple(k for k in self.feet if k != foot)
        com = self._com_goal
        if s >= 1.0 and swing_contact is False and self._probe < cfg.probe_depth:
            self._probe += cfg.probe_speed * dt
            p = self._goal.copy()
            p[2] -= self._probe
            vel = np.array([0.0, 0.0, -cfg.probe_speed])
            return CrawlReference("swing", foot, p, vel, stance, com, self.base_xy.copy(), self.base_yaw)
        if s >= 1.0:
            touchdown = True
            self._goal[2] -= self._probe
            p = self._goal.copy()
            self.feet[foot] = self._goal.copy()
            self.phase, self.t_phase = "shift", 0.0
            self.leg_index += 1
            self.legs_done += 1
            if self.leg_index % 4 == 0:
                self.cycles_done += 1
            vel = np.zeros(3)
        return CrawlReference(
            "swing", foot, p, vel, stance, com, self.base_xy.copy(), self.base_yaw, touchdown
        )

    def _foothold(self, foot: str, v: np.ndarray, wz: float) -> np.ndarray:
        cfg = self.config
        lead = cfg.swing_s + 0.5 * (cfg.cycle_s - cfg.swing_s)
        yaw = self.base_yaw + wz * lead
        base = self.base_xy + _rot2(self.base_yaw) @ v * lead
        goal_xy = base + _rot2(yaw) @ self.nominal[foot]
        start = self.feet[foot]
        d = goal_xy - start[:2]
        n = float(np.linalg.norm(d))
        if n > cfg.max_step:
            goal_xy = start[:2] + d * (cfg.max_step / n)
        return np.array([goal_xy[0], goal_xy[1], start[2]])
