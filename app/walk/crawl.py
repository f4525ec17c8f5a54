"""``lta-console walk --gait crawl``: the moving static crawl (TS4's opt-in) at a commanded velocity.

The crawl is the teleoperation controller's own gait (thesis §3.2.2; the CoM inside the
support triangle of every swing, moving all along: :mod:`lta_control.gait.moving_crawl`),
driven by U_cmd instead of the right hand. It reads the simulator's base state (the teleop controller's base
feedback); the estimator runs alongside and is scored, but does not steer.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from app.loop.heap import heap_for
from app.loop.link_guard import clock_and_controller, remote_report
from app.loop.runner import ControlLoop, TickRecord
from app.walk.config import MIN_STRIDE_S, WalkConfig, start
from app.walk.recorder import SensorNoise, WalkRecorder
from app.walk.velocity_profile import ProfileSample, VelocityProfile
from lta_control.estimation.state_estimator import EstimatorConfig, StateEstimator
from lta_control.metrics.locomotion_metrics import LocomotionMetrics, LocomotionMetricsConfig
from lta_control.policies.kinematic_walker import max_leg_length
from lta_control.teleop.controller import TeleopController
from lta_control.types import JointCommand, MeasuredState
from lta_control.wbc.support_polygon import signed_margin
from robots import registry
from robots.description import FOOT_ORDER


def run_crawl(cfg: WalkConfig, profile: VelocityProfile) -> dict:
    desc = registry.get(cfg.robot)
    rng = np.random.default_rng(cfg.seed)
    ctl = TeleopController(desc)
    q0, sim, friction = start(cfg, desc, ctl.frames, rng)
    ctl.reset(q0)
    dt = ctl.config.dt
    est = StateEstimator(desc, EstimatorConfig(dt=dt))
    est.reset(q0[:3].copy(), q0[3:7].copy())
    model = ctl.kin.model
    metrics = LocomotionMetrics(
        LocomotionMetricsConfig(
            mass_kg=float(pin.computeTotalMass(model)),
            tau_lim=np.array([j.effort for j in desc.joints]),
            max_leg_length_m=max_leg_length(ctl.kin, ctl.frames),
            min_stride_s=MIN_STRIDE_S,
        )
    )
    rec = WalkRecorder(model, ctl.frames.iq, ctl.frames.iv, metrics, desc.home_base_height, dt)
    ctl_loop = _EstimatedCrawl(ctl, est, SensorNoise(rng, cfg))
    clock, controller, guard = clock_and_controller(
        sim, ctl_loop, dt, round(cfg.duration_s / dt), cfg.link.stale_s
    )
    try:
        sink = _CrawlSink(ctl_loop, rec)
        with heap_for(clock) as heap:  # paced on a remote robot: no full collections mid-run
            ControlLoop(sim, controller, profile.at, clock, [sink]).run()
        remote = None if guard is None else remote_report(cfg.backend, sim, guard, clock, heap)  # type: ignore[arg-type]
    finally:
        sim.close()
    wall = clock.stop_timer()
    report = rec.report(
        {
            "robot": desc.name,
            "gait": "crawl",
            "method": "none",
            "profile": profile.description,
            "seed": cfg.seed,
            "state_source": "truth",
            "floor_friction": friction,
            "crawl_max_speed": ctl.config.ts4_crawl.max_speed,
        },
        [],
        ctl.qp_failures,
        wall,
    )
    m = np.asarray(sink.swing_margin)
    # Static or not, measured: the simulated CoM's depth inside the simulated stance feet.
    report["crawl_swing_com_margin_m"] = (
        {"min": float(m.min()), "p5": float(np.percentile(m, 5)), "median": float(np.median(m))}
        if m.size
        else None
    )
    return report if remote is None else report | remote


class _EstimatedCrawl:
    """The crawl's controller: the estimator runs on noisy sensors (scored, not steering);
    the crawl reads the measured base state. Input: a profile sample."""

    def __init__(self, ctl: TeleopController, est: StateEstimator, noise: SensorNoise) -> None:
        self.ctl, self.est, self.noise = ctl, est, noise
        self.estimate = None

    def step(self, t: float, m: MeasuredState, s: ProfileSample) -> JointCommand:
        assert m.imu is not None
        self.estimate = self.est.update(self.noise.imu(m.imu), self.noise.encoders(m.q), m.dq, m.foot_contact)
        return self.ctl.crawl_step(t, m, np.array([s.vx, s.vy]), s.wz)


class _CrawlSink:
    """Scores each tick against the command the crawl actually follows (its speed caps)."""

    def __init__(self, ctl: _EstimatedCrawl, rec: WalkRecorder) -> None:
        self.ctl, self.rec = ctl, rec
        self.c_ref = np.ones(4, dtype=bool)
        self.swing_margin: list[float] = []  # measured CoM inside the measured stance triangle, m

    def on_tick(self, r: TickRecord) -> bool:
        ctl, s, e = self.ctl.ctl, r.command, self.ctl.estimate
        assert e is not None
        crawl = ctl.walk_crawl
        assert crawl is not None
        v, wz = crawl.command(np.array([s.vx, s.vy]), s.wz)  # its speed caps, not its rate limit
        s = ProfileSample(float(v[0]), float(v[1]), wz, None)
        self.rec.tick_us.append(ctl.tick_us)
        for k, foot in enumerate(FOOT_ORDER):
            self.c_ref[k] = foot in ctl.stance
        feet, com = ctl.measured_feet, ctl.measured_com
        if len(ctl.stance) == 3 and feet is not None and com is not None:
            self.swing_margin.append(signed_margin(com[:2], np.array([feet[k][:2] for k in ctl.stance])))
        # One crawl cycle (four legs) is the gait cycle of the metrics.
        phase0 = (crawl.leg_index % 4 + (1.0 if crawl.phase == "swing" else 0.0) * 0.5) / 4.0
        return self.rec.record(
            r.t, r.state, e.base_pos, e.base_lin_vel, s, self.c_ref, "crawl", phase0, r.after.tau
        )
