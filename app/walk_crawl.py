"""``lta-console walk --gait crawl``: the static crawl of TS4 at a commanded velocity.

The crawl is the teleoperation controller's own gait (thesis §3.2.2; CoM shifted into
the next support triangle before each lift-off), driven by U_cmd instead of the
right hand. It reads the simulator's base state (the teleop controller's base
feedback); the estimator runs alongside and is scored, but does not steer.
"""

from __future__ import annotations

import time

import numpy as np
import pinocchio as pin

from app.velocity_profile import ProfileSample, VelocityProfile
from app.walk import MIN_STRIDE_S, SensorNoise, WalkConfig, WalkRecorder, seeded_start
from lta_control.estimation.state_estimator import EstimatorConfig, StateEstimator
from lta_control.metrics.locomotion_metrics import LocomotionMetrics, LocomotionMetricsConfig
from lta_control.policies.kinematic_walker import max_leg_length
from lta_control.teleop.controller import TeleopController
from robots import registry
from robots.description import FOOT_ORDER


def run_crawl(cfg: WalkConfig, profile: VelocityProfile) -> dict:
    desc = registry.get(cfg.robot)
    rng = np.random.default_rng(cfg.seed)
    ctl = TeleopController(desc)
    q0, sim, friction = seeded_start(desc, ctl.frames, rng)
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
    noise = SensorNoise(rng, cfg)
    c_ref = np.ones(4, dtype=bool)
    caps = ctl.config.crawl
    n = round(cfg.duration_s / dt)
    wall0 = time.perf_counter()
    for i in range(n):
        t = i * dt
        m = sim.state()
        e = est.update(noise.imu(sim.imu()), noise.encoders(m.q), m.dq, m.foot_contact)
        s = profile.at(t)
        out = ctl.crawl_step(t, m, np.array([s.vx, s.vy]), s.wz)
        # Scored against the command the crawl actually follows (its speed caps).
        v = np.array([s.vx, s.vy])
        n = float(np.linalg.norm(v))
        if n > caps.max_speed:
            v *= caps.max_speed / n
        s = ProfileSample(
            float(v[0]), float(v[1]), float(np.clip(s.wz, -caps.max_yaw_rate, caps.max_yaw_rate)), None
        )
        rec.tick_us.append(ctl.tick_us)
        sim.apply(out, dt)
        crawl = ctl.walk_crawl
        assert crawl is not None
        for k, foot in enumerate(FOOT_ORDER):
            c_ref[k] = foot in ctl.stance
        # One crawl cycle (four legs) is the gait cycle of the metrics.
        phase0 = (crawl.leg_index % 4 + (1.0 if crawl.phase == "swing" else 0.0) * 0.5) / 4.0
        if rec.record(t, m, e.base_pos, e.base_lin_vel, s, c_ref, "crawl", phase0, sim.tau):
            break
    wall = time.perf_counter() - wall0
    return rec.report(
        {
            "robot": desc.name,
            "gait": "crawl",
            "method": "none",
            "profile": profile.description,
            "seed": cfg.seed,
            "state_source": "truth",
            "floor_friction": friction,
            "crawl_max_speed": ctl.config.crawl.max_speed,
        },
        [],
        ctl.qp_failures,
        wall,
    )
