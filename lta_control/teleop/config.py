"""Tunable parameters of the teleoperation controller (one dataclass, units in names/docs)."""

from __future__ import annotations

from dataclasses import dataclass, field

from lta_control.errors import LtaError
from lta_control.gait.moving_crawl_config import MovingCrawlConfig
from lta_control.gait.static_crawl import CrawlConfig

#: TeleopConfig.ts4_locomotion choices: what drives the legs in TS4 with a periodic gait.
TS4_LOCOMOTION = ("kinematic", "lta-m")


class TeleopConfigError(LtaError, ValueError):
    """A TeleopConfig field has a value the controller cannot use (the message names it)."""


@dataclass
class TeleopConfig:
    """Weights, gains and strategy parameters.

    Gains are the K of eq 3.9 in 1/s (K·dt < 1 at 500 Hz). Weights are the w of
    eq 3.6; the thesis tuned them by trial in factors of 10, so did we, on the
    sample clip, for b1_z1; the same values drive the other robots unchanged.
    """

    dt: float = 0.002  # controller period, s (500 Hz)
    mu_position: float = 1.0  # eq 3.14 scale on hand displacement
    mu_rotation: float = 1.0
    # eq 3.9 gains, 1/s
    ee_gain: float = 150.0
    # Cap on the EE task's feedback speed (m/s, rad/s), see FrameTask.max_speed: a
    # 2 cm hand jump in TS1a otherwise made the body lurch and the feet slip in MuJoCo
    # (the robot slid 0.5 m back). Binds only for errors above cap/K (3 mm).
    ee_max_speed: tuple[float, float] = (0.5, 2.0)
    base_gain: float = 40.0
    foot_gain: float = 100.0
    com_gain: float = 10.0
    # eq 3.6 weights
    w_ee: float = 1.0
    w_base: float = 1.0
    w_base_hold: float = 0.05
    w_ee_hold: float = 0.3
    w_foot: float = 1.0
    w_com: float = 0.3
    w_joint: float = 0.02  # w_Jnt
    w_mnp: float = 0.2  # eq 3.11 split; w_prev = 1 - w_mnp
    w_camera: float = 0.02  # low-weight head -> camera orientation task (§3.2.2)
    camera_task: bool = False  # follow the operator's head with the camera frame
    com_margin: float = 0.03  # support polygon shrink, m
    # TS2b automatic stepping (eq 3.13): |D_x| or |D_y| above the limit for
    # com_residual_hold_s triggers one crawl cycle in the direction of D.
    com_residual_limit: float = 0.15  # m/s
    com_residual_hold_s: float = 0.3
    auto_step_length: float = 0.10  # m per foot per automatic cycle
    # An automatic step whose CoM has not got into the next triangle this long after its
    # shift is abandoned (named in the report), s; TS2b then tracks the hand without steps.
    auto_step_wait_s: float = 1.5
    # TS3: lift clearance and timings
    foot_clearance: float = 0.06  # m
    ts3_shift_s: float = 1.5
    ts3_lift_s: float = 0.6
    ts3_lower_s: float = 0.6
    ts3_shift_speed: float = 0.05  # m/s: longer shifts take distance / speed instead of ts3_shift_s
    # Give up the CoM shift (the robot holds on four feet, the reason reported) if the CoM
    # is not deep enough in the triangle or the body not settled this long after the shift, s.
    ts3_settle_timeout_s: float = 1.5
    # Weight of the base height/roll/pitch task that levels the base during the shift
    # (toward the nominal height above the feet); TS1/TS2 leave it lowered and tilted.
    ts3_w_base_level: float = 0.05
    ts3_w_com: float = 0.3  # TS3's CoM-shift weight
    ts3_max_offset: float = 0.12  # |foot displacement| cap from its lifted anchor, m
    ts3_triangle_margin: float = 0.06  # CoM must be this far inside before lift-off, m
    # Lift a foot only once the measured body has settled: the thesis' PD damping
    # (B1 Kd 8) leaves the body swaying for a while after a CoM shift.
    settle_speed: float = 0.03  # m/s, measured base horizontal speed
    # Fraction of the IK-vs-measured base pose error removed per tick (0 = open
    # loop as in the thesis; see TeleopController._base_feedback).
    # Stance-foot halts act on the sphere's contact point (rolling, no slip) rather
    # than its centre; see HaltConstraint.rolling_radius.
    rolling_feet: bool = False
    w_foot_orientation: float = 0.3
    halt_feet_at_measured: bool = True
    base_feedback: float = 1.0
    # TS4: hand offset -> body velocity (U_cmd). ts4_gait: "crawl" (the thesis' static
    # crawl, default), a periodic gait of the BGS ("trot", "walking_trot", ...) or "auto"
    # (Froude-governed): the latter two walk with the KinematicWalker.
    ts4_gait: str = "crawl"
    # What walks in TS4 with a periodic ts4_gait: "kinematic" (the KinematicWalker: BGS +
    # IK-WBC, arm welded to the base) or "lta-m" (π_LM + loco-manipulation WBC, the EE
    # holding its entry pose through M_cmd; lta_control/teleop/lta_m_walk.py). The app
    # loads the shipped policy for "lta-m" (TeleopController's ts4_policy).
    ts4_locomotion: str = "kinematic"
    ts4_lta_m_max_speed: tuple[float, float] = (1.1, 0.5)  # |v_xy| m/s, |ω_z| rad/s (Table 6.1 envelope)
    ts4_velocity_gain: float = 1.0  # (m/s) per m of hand offset
    ts4_yaw_gain: float = 1.0  # (rad/s) per rad of hand yaw
    ts4_deadband: float = 0.01  # m
    # TS5: home
    home_gain: float = 2.0  # 1/s
    w_home: float = 1.0
    w_home_base: float = 10.0  # base height/roll/pitch toward level at the nominal height
    # input
    debounce_s: float = 0.25
    # No operator frame for this long: TS0 (a stopped stream holds the robot within 100 ms).
    stream_timeout_s: float = 0.1
    crawl: CrawlConfig = field(default_factory=CrawlConfig)  # TS2b's automatic steps
    # ``walk --gait crawl`` (and TS4 with ts4_moving_crawl): the CoM keeps moving through
    # shifts and swings. Off for TS4 by default: on the sample clip's TS4 segment its
    # stance feet slipped up to 42 mm (171 before its CoM damping; 3 mm with the parked-CoM crawl).
    ts4_crawl: MovingCrawlConfig = field(default_factory=MovingCrawlConfig)
    ts4_moving_crawl: bool = False

    def __post_init__(self) -> None:
        if self.ts4_locomotion not in TS4_LOCOMOTION:
            raise TeleopConfigError(
                f"ts4_locomotion {self.ts4_locomotion!r}: choose one of {list(TS4_LOCOMOTION)}"
            )
        if self.ts4_locomotion == "lta-m" and self.ts4_gait == "crawl":
            raise TeleopConfigError(
                'ts4_locomotion "lta-m" walks a periodic gait, but ts4_gait is "crawl" (the static '
                'crawl): set ts4_gait to a BGS gait such as "trot"'
            )
