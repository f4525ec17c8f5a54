"""``lta-console walk``: headless walking in MuJoCo with the BGS, estimator and metrics.

Loop at 500 Hz (``app/loop``): MuJoCo sensors (IMU, joint encoders, foot touch) with
seeded noise → state estimator (§4.2.1) → walker (BGS + IK-WBC) → PD at 1 kHz. The
controller only sees the estimate; the simulator's ground truth is used for the report
(tracking error, falls, estimator drift) and the biomechanics metrics (energies).

Seeds randomise what a real run would: floor friction (×0.7–1.0), sensor noise, and
the initial joint angles (±0.02 rad).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from app.loop.heap import heap_for
from app.loop.link_guard import clock_and_controller, remote_report
from app.loop.runner import ControlLoop, TickRecord
from app.walk.config import GAIT_CHOICES, MIN_STRIDE_S, WalkConfig, WalkError, check, start
from app.walk.crawl import run_crawl
from app.walk.recorder import SensorNoise, WalkRecorder
from app.walk.velocity_profile import ProfileSample, VelocityProfile
from lta_control.estimation.state_estimator import EstimatorConfig, StateEstimator
from lta_control.gait.gait_table import Gait
from lta_control.gait.scheduler import VelocityCommand
from lta_control.metrics.locomotion_metrics import LocomotionMetrics, LocomotionMetricsConfig
from lta_control.policies.kinematic_walker import KinematicWalker, WalkerConfig
from lta_control.types import BaseState, JointCommand, MeasuredState
from robots import registry

__all__ = ["GAIT_CHOICES", "WalkConfig", "WalkError", "check", "run_walk"]


def run_walk(cfg: WalkConfig, profile: VelocityProfile) -> dict:
    """Run one walk; returns the report dict (see README, ``lta-console walk``)."""
    method = check(cfg)
    if cfg.gait == "crawl":
        return run_crawl(cfg, profile)
    desc = registry.get(cfg.robot)
    rng = np.random.default_rng(cfg.seed)
    wcfg = cfg.walker
    wcfg = WalkerConfig(**{**wcfg.__dict__, "scheduler": {**wcfg.scheduler, "method": method}})
    walker = KinematicWalker(desc, wcfg)
    q0, sim, friction = start(cfg, desc, walker.frames, rng)
    walker.reset(q0)
    est = StateEstimator(desc, EstimatorConfig(dt=wcfg.dt))
    est.reset(q0[:3].copy(), q0[3:7].copy())
    model = walker.kin.model
    mass = float(pin.computeTotalMass(model))
    tau_lim = np.array([j.effort for j in desc.joints])
    metrics = LocomotionMetrics(
        LocomotionMetricsConfig(
            mass_kg=mass, tau_lim=tau_lim, max_leg_length_m=walker.max_leg_length, min_stride_s=MIN_STRIDE_S
        )
    )
    fixed = None if cfg.gait == "auto" else Gait(cfg.gait)
    dt = wcfg.dt
    rec = WalkRecorder(model, walker.frames.iq, walker.frames.iv, metrics, walker.nominal_height, dt)
    ctl = EstimatedWalker(walker, est, SensorNoise(rng, cfg), cfg.state_source == "estimator", fixed)
    clock, controller, guard = clock_and_controller(
        sim, ctl, dt, round(cfg.duration_s / dt), cfg.link.stale_s
    )
    sinks: list = [_WalkSink(ctl, rec)]
    telemetry = None
    if cfg.rerun:
        from app.sinks.rerun_sink import RerunSink

        telemetry = RerunSink(cfg.rerun, sim, dt, extras=_walk_extras(walker), extra_groups=WALK_EXTRAS)
        for line in telemetry.lines:
            print(line, flush=True)
        sinks.append(telemetry)
    try:
        # paced on a remote robot: no full collections mid-run (app.loop.heap)
        with heap_for(clock) as heap:
            ControlLoop(sim, controller, profile.at, clock, sinks).run()
        remote = None if guard is None else remote_report(cfg.backend, sim, guard, clock, heap)  # type: ignore[arg-type]
        wall = clock.stop_timer()
    finally:
        if telemetry is not None:
            telemetry.close()
        sim.close()
    sched = walker.scheduler
    records = [*sched.transitions, *([sched.open_transition] if sched.in_transition else [])]
    transitions = [
        {
            "from": str(a.value),
            "to": str(b.value),
            "t_start": round(t0, 4),
            "t_end": None if t1 is None else round(t1, 4),
        }
        for a, b, t0, t1 in records
    ]
    report = rec.report(
        {
            "robot": desc.name,
            "gait": cfg.gait,
            "method": method.value,
            "profile": profile.description,
            "seed": cfg.seed,
            "state_source": cfg.state_source,
            "floor_friction": friction,
            "command_caps": {
                "speed_mps": walker.config.max_speed[0],
                "yaw_rate_radps": walker.config.max_speed[1],
            },
        },
        transitions,
        walker.qp_failures,
        wall,
    )
    return report if remote is None else report | remote


#: The walk's extra telemetry (app.sinks.rerun_sink): commanded and measured base velocity
#: (m/s, rad/s), leg phases, the scheduler's β_L / β_G (§5.2.2), Froude number and blend.
WALK_EXTRAS = (
    ("command_vx_vy_wz", 3),
    ("base_velocity_xy", 2),
    ("phase", 4),
    ("beta_L", 16),
    ("beta_G", 10),
    ("froude_blend", 2),
)


def _walk_extras(walker: KinematicWalker):
    out = np.full(sum(k for _, k in WALK_EXTRAS), np.nan)

    def extras(r: TickRecord) -> np.ndarray:
        c, v, ref = r.command, r.after.base_lin_vel, walker.reference
        out[0:3] = (c.vx, c.vy, c.wz)
        out[3:5] = v[:2]
        if ref is not None:
            out[5:9] = ref.phase
            out[9:25] = ref.beta_L
            out[25:35] = ref.beta_G
            out[35:37] = (ref.froude, ref.blend)
        return out

    return extras


class EstimatedWalker:
    """The walk's controller: noisy encoders and IMU → state estimator → kinematic walker
    (or the simulator's base state, ``use_estimate`` False). Input: a profile sample."""

    def __init__(
        self,
        walker: KinematicWalker,
        est: StateEstimator,
        noise: SensorNoise,
        use_estimate: bool,
        fixed: Gait | None,
    ) -> None:
        self.walker, self.est, self.noise = walker, est, noise
        self.use_estimate, self.fixed = use_estimate, fixed
        self.ws = BaseState(np.zeros(3), np.zeros(4), np.zeros(3), np.zeros(3))
        self.estimate = None

    def step(self, t: float, m: MeasuredState, s: ProfileSample) -> JointCommand:
        noise, ws = self.noise, self.ws
        assert m.imu is not None
        q_enc = noise.encoders(m.q)
        e = self.estimate = self.est.update(noise.imu(m.imu), q_enc, m.dq, m.foot_contact)
        if self.use_estimate:
            ws.position, ws.quat_xyzw, ws.lin_vel, ws.ang_vel = (
                e.base_pos,
                e.base_quat,
                e.base_lin_vel,
                e.base_ang_vel,
            )
        else:
            ws.position, ws.quat_xyzw = m.base_pos, m.base_quat
            ws.lin_vel, ws.ang_vel = m.base_lin_vel, m.base_ang_vel
        gait = s.gait if s.gait is not None else (self.fixed if self.fixed is not None else "auto")
        if isinstance(gait, str) and gait != "auto":
            gait = Gait(gait)
        return self.walker.step(t, ws, q_enc, VelocityCommand(s.vx, s.vy, s.wz, gait))


class _WalkSink:
    """Scores each tick against what the walker was asked (its capped command); ends the
    run when the robot falls."""

    def __init__(self, ctl: EstimatedWalker, rec: WalkRecorder) -> None:
        self.ctl, self.rec = ctl, rec

    def on_tick(self, r: TickRecord) -> bool:
        walker, rec, e = self.ctl.walker, self.rec, self.ctl.estimate
        rec.tick_us.append(walker.tick_us)
        ref = walker.reference
        assert ref is not None and e is not None
        name = "transition" if ref.kappa else ref.gait.value
        c = walker.command
        tracked = ProfileSample(c.vx, c.vy, c.wz, r.command.gait)
        return rec.record(
            r.t,
            r.state,
            e.base_pos,
            e.base_lin_vel,
            tracked,
            ref.c_ref,
            name,
            float(ref.phase[0]),
            r.after.tau,
        )
