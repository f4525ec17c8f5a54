"""Moving static crawl (``walk --gait crawl``; TS4 with ``ts4_moving_crawl``; thesis §3.2.2,
Fig 3.3): one foot at a time, the CoM inside the support triangle of the other three while it is in the air,
and moving all along (:mod:`~lta_control.gait.static_crawl` parks it for each shift and
swing; TS2b's automatic steps still use that one).

Pure planning, no solver: every tick :meth:`MovingCrawl.step` returns a
:class:`MovingCrawlReference` (which foot swings, where it should be, where the CoM
should be and how fast it moves) that a strategy turns into WBC tasks. Positions are
world frame, m. Feet keys follow ``robots.description.FOOT_ORDER`` (FL, FR, RL, RR).

Per leg: ``shift`` (4 feet down) → ``swing`` (the foot lifts on a sine apex profile
while moving to its foothold) → next leg. The CoM does not stop for either: its reference
moves along the commanded path all along, plus a sideways/fore-aft sway planned at each
leg's start over the coming cycle (:mod:`~lta_control.gait.crawl_sway`, one small QP) so
that it stays ``com_margin`` inside the support triangle of every swing and inside the
four feet in between. During a swing the reference is also clamped into the triangle
shrunk by the margin, so the reference stays static whatever the command does meanwhile
(it then moves slower than asked, never outside; the simulated body follows it only
approximately: ``walk``'s ``crawl_swing_com_margin_m``). If no sway keeps the margin, the shift
falls back to a minimum-jerk offset into the next triangle, taken more slowly.
Stopping the CoM for each shift, as the thesis' figure draws it, caps a crawl at about
step / cycle (0.025 m/s with the old 6 s cycles and 0.15 m steps); overlapping them, with
0.35 + 0.25 s legs and ~0.36 m steps, lets it walk at 0.15 m/s.

Footholds: the nominal stance offset (base-yaw frame) around the planned base position
half a stance period after touchdown (a Raibert-like choice that keeps each foot centred
under its hip over its stance). With no command and every foot at its nominal foothold
the crawl stands (it does not step in place) and the planner stays at a leg boundary.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from lta_control.gait.crawl_sway import SwayPhase, SwayPlan, plan_sway
from lta_control.gait.moving_crawl_config import MovingCrawlConfig
from lta_control.gait.static_crawl import CRAWL_SEQUENCE, CrawlReference, _rot2, _smooth
from lta_control.wbc.support_polygon import project_into, support_halfplanes


@dataclass
class MovingCrawlReference(CrawlReference):
    """What the WBC should do this tick: the static crawl's reference plus the CoM's
    velocity feed-forward."""

    com_velocity_xy: np.ndarray = field(default_factory=lambda: np.zeros(2))  # feed-forward, m/s


def _smooth_rate(s: float) -> float:
    """d/ds of :func:`_smooth`."""
    s = min(max(s, 0.0), 1.0)
    return 30.0 * s * s * (1.0 - s) ** 2


@dataclass
class MovingCrawl:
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
    config: MovingCrawlConfig = field(default_factory=MovingCrawlConfig)
    leg_index: int = 0
    phase: str = "shift"
    t_phase: float = 0.0
    _start: np.ndarray | None = None
    _goal: np.ndarray | None = None
    _com: np.ndarray | None = None  # CoM reference (x, y), m
    _com_offset: np.ndarray | None = None  # CoM - base in the base-yaw frame, m
    _path: np.ndarray | None = None  # the CoM reference less the shifts' sideways offsets, m
    _shift_offset: np.ndarray | None = None  # this shift's sideways offset, m
    _shift_duration: float = 0.0
    _sway: SwayPlan | None = None  # this leg's CoM sway (None: the leg-by-leg shift offset)
    _leg_t: float = 0.0  # time into the sway plan, s
    _com_rate: np.ndarray | None = None  # the sway's rate last tick, m/s
    _probe: float = 0.0
    _v_followed: np.ndarray = field(default_factory=lambda: np.zeros(2))  # rate-limited command, m/s
    cycles_done: int = 0
    legs_done: int = 0

    def __post_init__(self) -> None:
        self.feet = {k: np.array(v, dtype=float) for k, v in self.feet.items()}
        self.base_xy = np.array(self.base_xy, dtype=float)

    @property
    def velocity(self) -> np.ndarray:
        """The velocity the crawl follows now (body frame, m/s): the capped command, rate-limited."""
        return self._v_followed.copy()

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

    def command(self, v_cmd_xy: np.ndarray, yaw_rate: float) -> tuple[np.ndarray, float]:
        """The command the crawl can follow (body frame, m/s, rad/s): -v_x capped at
        max_backward_speed, |v_y| at max_lateral_speed, then |v| at max_speed, ω_z at
        max_yaw_rate. Not rate-limited (:attr:`velocity` is)."""
        cfg = self.config
        v = np.array(v_cmd_xy, dtype=float)[:2]
        v[0] = max(float(v[0]), -cfg.max_backward_speed)
        v[1] = min(max(float(v[1]), -cfg.max_lateral_speed), cfg.max_lateral_speed)
        speed = math.hypot(float(v[0]), float(v[1]))
        if speed > cfg.max_speed:
            v *= cfg.max_speed / speed
        return v, min(max(float(yaw_rate), -cfg.max_yaw_rate), cfg.max_yaw_rate)

    def _followed(self, dt: float, v_cmd_xy: np.ndarray, yaw_rate: float) -> tuple[np.ndarray, float]:
        """The capped command, its velocity moved toward it at most max_accel · dt per tick."""
        cfg = self.config
        v, wz = self.command(v_cmd_xy, yaw_rate)
        if cfg.max_accel > 0.0:
            d = v - self._v_followed
            n = math.hypot(float(d[0]), float(d[1]))
            step = cfg.max_accel * dt
            if n > step:
                v = self._v_followed + d * (step / n)
        self._v_followed = v
        return v, wz

    def step(
        self,
        dt: float,
        v_cmd_xy: np.ndarray,
        yaw_rate: float,
        com_xy: np.ndarray,
        swing_contact: bool | None = None,
    ) -> MovingCrawlReference:
        """Advance by dt (s) with body-frame velocity command (m/s) and yaw rate (rad/s).

        ``com_xy``: the CoM now (world, m); the reference starts there on the first call
        and then follows its own plan. ``swing_contact``: the measured contact of the
        swinging foot, if known. At the end of the swing a foot that has not touched the
        ground keeps descending at ``probe_speed`` (up to ``probe_depth``) before it is
        declared down: a foot latched in the air would leave the robot on three legs
        while the WBC believes it stands on four.
        """
        cfg = self.config
        if self._com is None:
            self._com = np.array(com_xy[:2], dtype=float)
            self._com_offset = _rot2(self.base_yaw).T @ (self._com - self.base_xy)
            self._path = self._com.copy()
        v, wz = self._followed(dt, v_cmd_xy, yaw_rate)
        foot = self.swing_foot
        if self.phase == "shift" and self.t_phase == 0.0 and self._idle(v, wz):
            return self._reference("shift", None, None, None, tuple(self.feet), np.zeros(2))
        v_world = _rot2(self.base_yaw) @ v
        self.base_yaw += wz * dt
        if self.phase == "shift":
            if self.t_phase == 0.0:
                self._plan_leg(foot, v, v_world)
            self.t_phase += dt
            com_vel = self._advance(dt, v_world, self._polygon(None))
            ref = self._reference("shift", None, None, None, tuple(self.feet), com_vel)
            if self.t_phase >= self._shift_duration:
                self.t_phase = 0.0
                if self._depth(foot) >= cfg.com_margin - 1e-9:
                    self.phase = "swing"
                    self._start = self.feet[foot].copy()
                    self._goal = self._foothold(foot, v, wz)
                else:  # not deep enough yet (the command changed): another shift, from here
                    self._sway = None
                    self._plan_shift(foot, v_world)
                    self.t_phase = 1e-12  # still mid-leg: not a place to stop
            return ref
        assert self._start is not None and self._goal is not None
        stance = tuple(k for k in self.feet if k != foot)
        self.t_phase += dt
        s = min(self.t_phase / cfg.swing_s, 1.0)
        sx = _smooth(s)
        p = self._start + (self._goal - self._start) * sx
        p[2] = (
            self._start[2] + (self._goal[2] - self._start[2]) * sx + cfg.step_height * math.sin(math.pi * s)
        )
        vel = (self._goal - self._start) * (_smooth_rate(s) / cfg.swing_s)
        vel[2] += cfg.step_height * math.pi * math.cos(math.pi * s) / cfg.swing_s
        if s >= 1.0 and swing_contact is False and self._probe < cfg.probe_depth:
            # Probing for the ground: the CoM waits (its triangle is the one planned for).
            self._probe += cfg.probe_speed * dt
            p = self._goal.copy()
            p[2] -= self._probe
            vel = np.array([0.0, 0.0, -cfg.probe_speed])
            self._com_rate = np.zeros(2)
            return self._reference("swing", foot, p, vel, stance, np.zeros(2))
        if s < 1.0:
            com_vel = self._advance(dt, v_world, self._polygon(foot))
            return self._reference("swing", foot, p, vel, stance, com_vel)
        self._goal[2] -= self._probe
        p = self._goal.copy()
        self.feet[foot] = self._goal.copy()
        self.phase, self.t_phase = "shift", 0.0
        self._probe = 0.0
        self.leg_index += 1
        self.legs_done += 1
        if self.leg_index % 4 == 0:
            self.cycles_done += 1
        return self._reference("swing", foot, p, np.zeros(3), stance, np.zeros(2), touchdown=True)

    # -- planning ------------------------------------------------------------------------
    def _plan_leg(self, foot: str, v: np.ndarray, v_world: np.ndarray) -> None:
        """The sway over this leg and the next three (a cycle), replanned at every leg;
        the leg-by-leg shift offset if no sway keeps the margin at this speed."""
        cfg = self.config
        assert self._com is not None and self._path is not None
        feet = {k: f[:2].copy() for k, f in self.feet.items()}
        phases: list[SwayPhase] = []
        t = 0.0
        base0 = self._base_xy()
        for j in range(4):
            k = CRAWL_SEQUENCE[(self.leg_index + j) % 4]
            phases.append(SwayPhase(cfg.shift_s, np.array(list(feet.values()))))
            t += cfg.shift_s
            phases.append(SwayPhase(cfg.swing_s, np.array([f for kk, f in feet.items() if kk != k]), True))
            feet[k] = self._foothold(k, v, 0.0, base0 + v_world * t)[:2]
            t += cfg.swing_s
        rate = self._com_rate if self._com_rate is not None else np.zeros(2)
        self._sway = plan_sway(
            phases, self._path, v_world, self._com - self._path, rate, cfg.com_margin, cfg.sway_sample_s
        )
        self._leg_t = 0.0
        if self._sway is None:
            self._plan_shift(foot, v_world)

    def _advance(self, dt: float, v_world: np.ndarray, polygon: tuple[np.ndarray, np.ndarray]) -> np.ndarray:
        """Move the CoM reference one tick along the path plus its sway; its velocity (m/s)."""
        assert self._com is not None and self._path is not None
        if self._sway is not None:
            self._leg_t += dt
            off, rate = self._sway.at(self._leg_t)
            sway = off - (self._com - self._path)
        elif self.phase == "shift":
            assert self._shift_offset is not None
            s0 = (self.t_phase - dt) / self._shift_duration
            s1 = self.t_phase / self._shift_duration
            sway = self._shift_offset * (_smooth(s1) - _smooth(s0))
            rate = self._shift_offset * _smooth_rate(s1) / self._shift_duration
        else:
            sway, rate = np.zeros(2), np.zeros(2)
        self._move_com(v_world * dt + sway, polygon, sway)
        self._com_rate = rate
        return v_world + rate

    def _plan_shift(self, foot: str, v_world: np.ndarray) -> None:
        """Sideways offset and duration of the shift before ``foot`` lifts: the swing's CoM
        path (from the shift's end, v_world · swing_s long) lies com_margin inside the
        swing's triangle. If no such path exists at this speed, the CoM goes to the nearest
        point of the shrunk triangle (and the swing's clamp slows it down)."""
        cfg = self.config
        assert self._com is not None
        N, d = support_halfplanes(self.support_triangle(foot), cfg.com_margin)
        tight = d - np.maximum(N @ (v_world * cfg.swing_s), 0.0)
        end = self._com + v_world * cfg.shift_s
        target = project_into(end, N, tight)
        if target is None:
            target = project_into(end, N, d)
        if target is None:  # degenerate triangle: shift as little as possible
            target = end
        # A shift that would move sideways faster than shift_speed takes longer, to the
        # same end point (the CoM then moves slower than commanded for that shift).
        duration = max(cfg.shift_s, 1.875 * float(np.linalg.norm(target - end)) / cfg.shift_speed)
        self._shift_offset = target - (self._com + v_world * duration)
        self._shift_duration = duration

    def _polygon(self, lifted: str | None) -> tuple[np.ndarray, np.ndarray]:
        pts = np.array([f[:2] for k, f in self.feet.items() if k != lifted])
        return support_halfplanes(pts, self.config.com_margin)

    def _depth(self, lifted: str) -> float:
        """How deep the CoM reference is inside the support triangle without ``lifted``, m."""
        N, d = support_halfplanes(self.support_triangle(lifted), 0.0)
        assert self._com is not None
        return float(np.min(d - N @ self._com))

    def _move_com(self, delta: np.ndarray, polygon: tuple[np.ndarray, np.ndarray], sway: np.ndarray) -> None:
        """Move the CoM reference by ``delta`` (m), clamped into the shrunk polygon; a
        reference already outside it (a shift still on its way in) is not pulled back.
        The path (footholds) moves as much, less ``sway`` (the shift's offset this tick):
        the feet follow the body's progress, not its sideways sway."""
        assert self._com is not None and self._path is not None
        N, d = polygon
        new = self._com + delta
        if np.all(N @ self._com <= d + 1e-9) and not np.all(N @ new <= d + 1e-9):
            clamped = project_into(new, N, d)
            new = clamped if clamped is not None else self._com
        self._path = self._path + (new - self._com) - sway
        self._com = new

    def _idle(self, v: np.ndarray, wz: float) -> bool:
        """No command, every foot at its foothold: stand (the planner stays at the boundary)."""
        cfg = self.config
        if math.hypot(float(v[0]), float(v[1])) >= cfg.idle_speed or abs(wz) >= cfg.idle_yaw_rate:
            return False
        base = self._base_xy()
        R = _rot2(self.base_yaw)
        return all(
            float(np.linalg.norm(self.feet[k][:2] - (base + R @ self.nominal[k]))) <= cfg.idle_tolerance
            for k in self.feet
        )

    def _base_xy(self) -> np.ndarray:
        """The planned base position: the CoM path less the CoM's offset from the base."""
        assert self._path is not None and self._com_offset is not None
        return self._path - _rot2(self.base_yaw) @ self._com_offset

    def _reference(
        self,
        phase: str,
        foot: str | None,
        p: np.ndarray | None,
        vel: np.ndarray | None,
        stance: tuple[str, ...],
        com_vel: np.ndarray,
        touchdown: bool = False,
    ) -> MovingCrawlReference:
        assert self._com is not None
        self.base_xy = self._base_xy()
        return MovingCrawlReference(
            phase,
            foot,
            p,
            vel,
            stance,
            self._com.copy(),
            self.base_xy.copy(),
            self.base_yaw,
            touchdown,
            np.array(com_vel, dtype=float),
        )

    def _foothold(self, foot: str, v: np.ndarray, wz: float, base_xy: np.ndarray | None = None) -> np.ndarray:
        """Where ``foot`` lands if it lifts off with the base at ``base_xy`` (default: now)."""
        cfg = self.config
        lead = cfg.swing_s + 0.5 * (cfg.cycle_s - cfg.swing_s)
        yaw = self.base_yaw + wz * lead
        base = (self._base_xy() if base_xy is None else base_xy) + _rot2(self.base_yaw) @ v * lead
        goal_xy = base + _rot2(yaw) @ self.nominal[foot]
        start = self.feet[foot]
        d = goal_xy - start[:2]
        n = float(np.linalg.norm(d))
        if n > cfg.max_step:
            goal_xy = start[:2] + d * (cfg.max_step / n)
        return np.array([goal_xy[0], goal_xy[1], start[2]])
