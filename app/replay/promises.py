"""Does every strategy keep its Table 3.1 promise? A replay observer that checks, per episode.

An episode is one stretch of one strategy (entry to exit). :class:`PromiseChecker` is an
``observer`` for :func:`app.replay.run.run_replay`; it reads the measured robot (forward
kinematics of the simulated state, as the controller sees it) and the controller's targets,
and lists each broken promise as a :class:`BrokenPromise` (strategy, kind, what was seen).

The promises and their thresholds (world frame, metres, radians):
- every strategy but TS0: stance feet stay where they were put (``stance_slip``: a foot
  in stance moves > ``STANCE_SLIP_M`` from where it was 0.2 s after it landed);
- TS1a/TS1c: the EE follows the hand (eq 3.14): at the episode's end, once the target has
  moved ≥ 2 cm, the EE is within ``FOLLOW_TOLERANCE_M`` of its target's displacement, or its
  displacement projected on the target's is 0.6-1.3 of it and points the same way (cosine
  ≥ 0.8) (``ee_not_following``);
- TS2a/b, TS3: the EE stays halted in the world (``ee_moved``: > ``HALTED_EE_M``, or
  ``HALTED_EE_STEPPING_M`` through TS2b's automatic steps); TS2a/b without steps: the base
  follows its target as TS1's EE does (``base_not_following``);
- TS3: the foot lifts by half the clearance unless the strategy gave up, naming why, or
  the operator left before the shift could end (``no_lift``); while it is up the CoM stays
  inside the other three feet (``com_outside``);
- TS4: the EE stays where it was relative to the base (``ee_moved``, > ``HALTED_EE_STEPPING_M``)
  and a velocity command held ≥ 3 s moves the base ≥ 2 cm (``base_not_moving``);
- TS5, held ≥ 5 s: home, i.e. roll and pitch ≤ ``HOME_TILT_RAD``, the height above the
  feet within ``HOME_HEIGHT_M`` of where the robot stood at the session's start (PD sag
  included), arm joints within ``HOME_JOINT_RAD``
  (``not_home``);
- a selection of TS0 obeyed within ``TS0_LATENCY_S`` (``ts0_slow``, the strategy left).
Falls, joint-limit violations and QP failures come from the replay report itself.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

from lta_control.teleop.config import TeleopConfig
from lta_control.types import MeasuredState
from lta_control.wbc.support_polygon import signed_margin
from robots.description import FOOT_ORDER

STANCE_SLIP_M = 0.025
HALTED_EE_M = 0.05
HALTED_EE_STEPPING_M = 0.06
HOME_TILT_RAD = 0.03
HOME_HEIGHT_M = 0.02
HOME_JOINT_RAD = 0.1
TS0_LATENCY_S = 1.0
#: a follower this close to its commanded displacement follows, whatever the ratio (TS2 names
#: what holds its base back beyond it: ``BASE_SHORT_M`` in lta_control/teleop/strategies.py)
FOLLOW_TOLERANCE_M = 0.015
_LATCH_S = 0.2
_STAND_S = 1.0  # the home stance is measured this long into the session (its TS0 lead-in)


@dataclass(frozen=True)
class BrokenPromise:
    """One broken promise: the strategy, its kind (see the module docstring), when (s), what."""

    strategy: str
    kind: str
    t: float
    detail: str


@dataclass(frozen=True)
class EpisodeFacts:
    """What one episode did, measured: its strategy and span (s), the TS3 foot's highest
    rise above where it stood, the EE's largest move in the world, the base's displacement
    and height change over the episode and its lowest height change on the way (m),
    whether TS2b stepped, the give-up reason, and (TS5) why the robot is not home at the
    end (None: home)."""

    strategy: str
    t0: float
    t1: float
    foot_rise_m: float
    ee_moved_m: float
    base_moved_m: float
    base_dz_m: float
    base_dz_min_m: float
    stepped: bool
    gave_up: str | None
    not_home: str | None


@dataclass
class _Episode:
    name: str
    t0: float
    ee0: np.ndarray
    ee_base0: np.ndarray
    base0: np.ndarray
    target0: np.ndarray | None = None
    base_target0: np.ndarray | None = None
    ee_drift: float = 0.0
    ee_local_drift: float = 0.0
    lift: float = 0.0
    moving_s: float = 0.0
    auto_steps: int = 0
    gave_up: str | None = None
    shift_s: float = 0.0
    com_outside: float = 0.0
    feet_t: dict[str, float] = field(default_factory=dict)
    feet_p: dict[str, np.ndarray] = field(default_factory=dict)
    slip: float = 0.0
    foot_z0: float = 0.0
    dz_min: float = 0.0
    said_why: str = ""  # TS2: what the strategy said holds its base back (last tick)
    # the last tick's measured base position, EE, EE target, base target and measurement
    last_base: np.ndarray | None = None
    last_ee: np.ndarray | None = None
    last_target: np.ndarray | None = None
    last_base_target: np.ndarray | None = None
    last_m: MeasuredState | None = None


def _follow(d_cmd: np.ndarray, d_got: np.ndarray) -> str | None:
    """Why ``d_got`` does not follow ``d_cmd`` (scale 0.6-1.3, cosine ≥ 0.8), or None."""
    n = float(np.linalg.norm(d_cmd))
    if n < 0.02 or float(np.linalg.norm(d_got - d_cmd)) < FOLLOW_TOLERANCE_M:
        return None
    scale = float(d_got @ d_cmd) / (n * n)
    cos = float(d_got @ d_cmd) / (n * max(float(np.linalg.norm(d_got)), 1e-9))
    if 0.6 <= scale <= 1.3 and cos >= 0.8:
        return None
    return f"commanded {n * 1e3:.0f} mm, got {scale:.2f} of it at cosine {cos:.2f}"


class PromiseChecker:
    """``observer(t, controller, sim)`` for ``run_replay``; :attr:`broken` after the run."""

    def __init__(self) -> None:
        self.broken: list[BrokenPromise] = []
        #: (strategy, what it said) for promises not kept whose reason the strategy named
        self.named: list[tuple[str, str]] = []
        #: what each finished episode did (tests read it)
        self.episodes: list[EpisodeFacts] = []
        self.ep: _Episode | None = None
        self._latencies_seen = 0
        #: the base's height above the feet, standing at home before the first gesture (m)
        self.standing_height: float | None = None
        self._last_t = 0.0

    def __call__(self, t: float, ctl, sim) -> None:
        self._last_t = t
        if self.standing_height is None and ctl.measured is not None and t >= _STAND_S:
            feet_z = float(np.mean([ctl.measured_feet[k][2] for k in FOOT_ORDER]))
            self.standing_height = float(ctl.measured.base_pos[2]) - feet_z
        name = str(ctl.strategy.name)
        if self.ep is None or self.ep.name != name:
            self._close(ctl)
            self.ep = self._open(t, name, ctl) if name != "TS0" and ctl.measured is not None else None
        if len(getattr(ctl, "ts0_latencies", ())) > self._latencies_seen:
            for lat in ctl.ts0_latencies[self._latencies_seen :]:
                if lat > TS0_LATENCY_S:
                    left = ctl.transitions[-2][0] if len(ctl.transitions) > 1 else "?"
                    self._broke(str(left), "ts0_slow", t, f"TS0 obeyed after {lat:.2f} s")
            self._latencies_seen = len(getattr(ctl, "ts0_latencies", ()))
        if self.ep is not None and ctl.measured is not None:
            self._tick(t, ctl, self.ep)

    def finish(self, ctl) -> list[BrokenPromise]:
        """Close the last episode; the broken promises of the whole run."""
        self._close(ctl)
        self.ep = None
        return self.broken

    # -- episodes ---------------------------------------------------------------------------
    def _open(self, t: float, name: str, ctl) -> _Episode:
        ee = ctl.measured_kin.ee_position().copy()
        m = ctl.measured
        R = Rotation.from_quat(m.base_quat).as_matrix()
        ep = _Episode(name, t, ee, R.T @ (ee - m.base_pos), m.base_pos.copy())
        ep.auto_steps = ctl.auto_steps
        if name.startswith("TS3"):
            foot = ctl.strategy.foot
            ep.foot_z0 = float(ctl.measured_feet[foot][2])
        return ep

    def _tick(self, t: float, ctl, ep: _Episode) -> None:
        m, s = ctl.measured, ctl.strategy
        ee = ctl.measured_kin.ee_position()
        R = Rotation.from_quat(m.base_quat).as_matrix()
        ep.ee_drift = max(ep.ee_drift, float(np.linalg.norm(ee - ep.ee0)))
        ep.ee_local_drift = max(
            ep.ee_local_drift, float(np.linalg.norm(R.T @ (ee - m.base_pos) - ep.ee_base0))
        )
        if ctl.ee_target is not None and ep.target0 is None and t - ep.t0 > 0.05:
            ep.target0 = ctl.ee_target[0].copy()
        base_task = getattr(s, "base_task", None)
        if ep.name.startswith("TS2") and base_task is not None and ep.base_target0 is None:
            ep.base_target0 = np.array(base_task.p_target, dtype=float)
        for k in FOOT_ORDER:  # stance feet stay put
            p = ctl.measured_feet[k]
            if k not in ctl.stance or (not bool(m.foot_contact[FOOT_ORDER.index(k)]) and k not in ep.feet_p):
                ep.feet_t.pop(k, None)
                ep.feet_p.pop(k, None)
                continue
            t_in = ep.feet_t.setdefault(k, t)
            if k not in ep.feet_p and t - t_in >= _LATCH_S:
                ep.feet_p[k] = p.copy()
            elif k in ep.feet_p:
                ep.slip = max(ep.slip, float(np.linalg.norm(p - ep.feet_p[k])))
        if ep.name.startswith("TS3"):
            ep.shift_s = float(getattr(s, "shift_s", 0.0))
            ep.gave_up = getattr(s, "gave_up", None)  # (getattr: the checker also runs on older code)
            up = float(ctl.measured_feet[s.foot][2]) - ep.foot_z0
            ep.lift = max(ep.lift, up)
            if up > 0.01 and s.phase in ("lift", "teleop"):
                others = np.array([ctl.measured_feet[k][:2] for k in FOOT_ORDER if k != s.foot])
                ep.com_outside = min(ep.com_outside, signed_margin(ctl.measured_com[:2], others))
        if ep.name.startswith("TS2"):
            ep.said_why = getattr(s, "waiting", "")
        if ep.name == "TS4" and float(np.linalg.norm(ctl.velocity_command[:2])) > 0.03:
            ep.moving_s += ctl.config.dt
        ep.dz_min = min(ep.dz_min, float(m.base_pos[2] - ep.base0[2]))
        ep.last_base = m.base_pos.copy()
        ep.last_ee = ee.copy()
        ep.last_target = None if ctl.ee_target is None else ctl.ee_target[0].copy()
        ep.last_base_target = None if base_task is None else np.array(base_task.p_target, dtype=float)
        ep.last_m = m

    def _close(self, ctl) -> None:
        ep = self.ep
        if ep is None or ep.last_ee is None:  # no measured tick in it
            return
        t, name, cfg = self._last_t, ep.name, ctl.config
        lasted = t - ep.t0
        stepped = ctl.auto_steps > ep.auto_steps
        self.episodes.append(
            EpisodeFacts(
                name,
                round(ep.t0, 3),
                round(t, 3),
                ep.lift,
                ep.ee_drift,
                float(np.linalg.norm(ep.last_base - ep.base0)),
                float(ep.last_base[2] - ep.base0[2]),
                ep.dz_min,
                stepped,
                ep.gave_up,
                _not_home(ctl, ep.last_m, self.standing_height) if name == "TS5" else None,
            )
        )
        if ep.slip > STANCE_SLIP_M:
            self._broke(name, "stance_slip", t, f"a stance foot moved {ep.slip * 1e3:.0f} mm")
        if name in ("TS1a", "TS1c") and ep.target0 is not None and ep.last_target is not None:
            why = _follow(ep.last_target - ep.target0, ep.last_ee - ep.ee0)
            if why:
                self._broke(name, "ee_not_following", t, why)
        if name.startswith(("TS2", "TS3")):
            limit = HALTED_EE_STEPPING_M if stepped else HALTED_EE_M
            if ep.ee_drift > limit:
                self._broke(name, "ee_moved", t, f"halted EE moved {ep.ee_drift * 1e3:.0f} mm in the world")
        if name.startswith("TS2") and not stepped and ep.base_target0 is not None:
            why = _follow(ep.last_base_target - ep.base_target0, ep.last_base - ep.base0)
            if why and lasted > 2.0:
                if ep.said_why:  # not followed, but the strategy said why
                    self.named.append((name, ep.said_why))
                else:
                    self._broke(name, "base_not_following", t, why)
        if name.startswith("TS3"):
            needed = ep.shift_s + getattr(cfg, "ts3_settle_timeout_s", 1.5) + cfg.ts3_lift_s
            if ep.lift < 0.5 * cfg.foot_clearance and ep.gave_up is None and lasted > needed:
                self._broke(
                    name, "no_lift", t, f"foot rose {ep.lift * 1e3:.0f} mm in {lasted:.1f} s, no reason given"
                )
            if ep.com_outside < 0.0:
                self._broke(
                    name, "com_outside", t, f"CoM {-ep.com_outside * 1e3:.0f} mm outside the triangle"
                )
        if name == "TS4":
            if ep.ee_local_drift > HALTED_EE_STEPPING_M:
                self._broke(name, "ee_moved", t, f"EE moved {ep.ee_local_drift * 1e3:.0f} mm on the base")
            moved = float(np.linalg.norm((ep.last_base - ep.base0)[:2]))
            if ep.moving_s >= 3.0 and moved < 0.02:
                self._broke(
                    name, "base_not_moving", t, f"base moved {moved * 1e3:.0f} mm in {ep.moving_s:.1f} s"
                )
        if name == "TS5" and lasted >= 5.0:
            why = _not_home(ctl, ep.last_m, self.standing_height)
            if why:
                self._broke(name, "not_home", t, why)

    def _broke(self, strategy: str, kind: str, t: float, detail: str) -> None:
        self.broken.append(BrokenPromise(strategy, kind, round(t, 3), detail))


def _not_home(ctl, m, standing_height: float) -> str | None:
    """Why the measured robot ``m`` is not home (attitude, its height above the feet against
    ``standing_height``, the height it stood at when the session began, and arm joints)."""
    roll, pitch, _ = Rotation.from_quat(m.base_quat).as_euler("xyz")
    feet_z = float(np.mean([ctl.measured_feet[k][2] for k in FOOT_ORDER]))
    dz = float(m.base_pos[2]) - feet_z - standing_height
    home = ctl.frames.joints_of(ctl.frames.home_q())
    arm = [i for i, j in enumerate(ctl.desc.joints) if j.name in ctl.desc.arm_joints]
    dq = float(np.max(np.abs(m.q[arm] - home[arm]))) if arm else 0.0
    bad = []
    if max(abs(roll), abs(pitch)) > HOME_TILT_RAD:
        bad.append(f"roll {roll:.3f} pitch {pitch:.3f} rad")
    if abs(dz) > HOME_HEIGHT_M:
        bad.append(f"height {dz * 1e3:+.0f} mm off the starting stance")
    if dq > HOME_JOINT_RAD:
        bad.append(f"an arm joint {dq:.2f} rad from home")
    return ", ".join(bad) or None if not math.isnan(dz) else "no measurement"


@dataclass(frozen=True)
class SessionOutcome:
    """A clip replayed with its promises checked: the replay report and what broke."""

    report: dict
    broken: tuple[BrokenPromise, ...]
    named: tuple[tuple[str, str], ...] = ()
    episodes: tuple[EpisodeFacts, ...] = ()

    @property
    def failed(self) -> bool:
        """A fall, a joint-limit violation, a QP failure or a broken promise."""
        r = self.report
        return bool(r["fell"] or r["joint_limit_violations"] or r["qp_failures"] or self.broken)


def check_session(
    clip: Path, robot: str, teleop: TeleopConfig | None = None, trace: Path | None = None
) -> SessionOutcome:
    """Replay ``clip`` on ``robot`` in MuJoCo (simulated clock, metrics in-process, the
    per-tick CSV at ``trace`` if given) with a :class:`PromiseChecker` watching every tick."""
    from app.replay.run import ReplayConfig, run_replay  # run imports this module's neighbours

    checker = PromiseChecker()
    holder: dict = {}

    def observe(t: float, ctl, sim) -> None:
        holder["ctl"] = ctl
        checker(t, ctl, sim)

    cfg = ReplayConfig(
        clip=clip, robot=robot, metrics_process=False, teleop=teleop or TeleopConfig(), trace=trace
    )
    report = run_replay(cfg, observe)
    broken = tuple(checker.finish(holder["ctl"]))
    return SessionOutcome(report, broken, tuple(checker.named), tuple(checker.episodes))
