"""Configuration of the moving static crawl (:mod:`lta_control.gait.moving_crawl`): its
timing, geometry, command limits and the gains the teleop controller uses while it runs,
with the MuJoCo measurements behind the defaults."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class MovingCrawlConfig:
    """Static crawl timing and geometry.

    shift_s: shortest 4-foot phase before a lift-off, s; a shift whose sideways offset
    would move faster than shift_speed (m/s, the minimum-jerk peak) takes longer.
    swing_s: swing duration, s. probe_speed, probe_depth: touchdown search below the
    planned foothold. com_margin: how deep inside the support triangle the CoM reference
    stays during a swing (and inside the four-foot polygon during a shift), m.
    step_height: swing apex above the stance height, m. max_speed: |v_xy| cap, m/s (one
    cycle's travel, max_speed · cycle_s, must fit in max_step); max_lateral_speed: |v_y|
    cap, max_backward_speed: cap on -v_x, m/s (body frame); max_yaw_rate: rad/s;
    max_accel: the followed velocity moves toward the (capped) command at most this fast,
    m/s² (0: off). max_step: cap on one foot's displacement per swing, m. idle_speed
    (m/s), idle_yaw_rate (rad/s): below both the command is zero, and with every foot
    within idle_tolerance (m) of its foothold the crawl stands instead of stepping in place.
    sway_sample_s: the sway QP's sample period, s. com_gain: the crawl's CoM task gain,
    1/s (its reference moves all the time and carries a velocity feed-forward; in
    MuJoCo, b1_z1 at 0.15 m/s, 1/s walked on 4 of 4 runs, 0.5 and 2-10 1/s fell).
    base_feedback: the fraction of the IK-vs-measured base pose error the teleop
    controller removes per tick while this crawl runs (its ``TeleopConfig.base_feedback``
    is 1, a full reset, for the strategies that stand). com_damping: the CoM task's
    velocity feed-forward gains ``com_damping · (v_ref - v_base)`` with v_base the measured
    base velocity (dimensionless; 0: off).

    Measured in MuJoCo (b1_z1, ``walk --gait crawl``, CSV profiles of 12 s and the
    10 s ramp; the profiles and figures are in this change's closing note):

    - com_margin: the forward crawl's median velocity error is mostly its sideways sway,
      which the margin sizes. At 0.04 m the body's median |v_y| was 0.072 m/s (the sway
      plan's own 0.055), at 0.02 m 0.036; ``ramp:0.15:0.1`` in 10 s: median error
      0.077-0.087 m/s at 0.04 m, 0.041-0.046 at 0.02 m.
    - base_feedback: with the IK base reset onto the measured one every tick (1), the body
      ran ~0.1 m ahead of its CoM reference on that ramp, so the footholds, planned about
      the reference, fell behind it (seed 0 fell at 11.8 s of 14); 0.1 kept it on.
    - com_damping: the body's sideways mode on the PD legs is lightly damped: crawling
      sideways at 0.03 m/s the body overshot the reference by 7 cm and kept moving 0.3 s
      against the IK's commanded CoM rate, then fell (so did backward at 0.03 m/s and
      turning at 0.2 rad/s). With 4: sideways, backward, turning, arcs and stop-and-go
      profiles walk; 2 still fell on some of them, 6 was no better.
    - The caps and the acceleration limit are where the crawl stops falling: sideways
      0.05 m/s fell in 1 of 4 runs, 0.04 in none of 6; backward 0.07 fell on 1 of 4 seeds,
      0.05 on none; turning in place 0.2 rad/s fell on 1 of 2, 0.1 on none; a forward
      0.15 → backward 0.1 → sideways profile fell on 2 of 2 seeds with the followed
      velocity limited to 0.15 m/s², on none at 0.1 m/s².
    """

    shift_s: float = 0.35
    shift_speed: float = 0.2
    swing_s: float = 0.25
    com_margin: float = 0.02
    probe_speed: float = 0.1
    probe_depth: float = 0.04
    step_height: float = 0.07
    max_speed: float = 0.16
    max_lateral_speed: float = 0.04
    max_backward_speed: float = 0.05
    max_yaw_rate: float = 0.1
    max_accel: float = 0.1
    max_step: float = 0.4
    idle_speed: float = 0.005
    idle_yaw_rate: float = 0.005
    idle_tolerance: float = 0.02
    sway_sample_s: float = 0.05
    com_gain: float = 1.0
    base_feedback: float = 0.1
    com_damping: float = 4.0

    @property
    def cycle_s(self) -> float:
        """Nominal cycle (four legs at the shortest shift), s."""
        return 4.0 * (self.shift_s + self.swing_s)
