"""The serve loop's guard against RT throttling, run in-process on real MuJoCo physics."""

from __future__ import annotations

from app.service import ControlService, ServeConfig


def test_cpu_share_guard_lengthens_the_rest_of_a_loop_that_would_be_throttled():
    """With no rest at all the loop spins through every tick's slack (~100 % of a CPU, which
    SCHED_FIFO's throttling would stop for 50 ms a second); the guard must lengthen its
    rest until the loop thread's CPU share falls to the configured ceiling."""
    cfg = ServeConfig(duration_s=5.0, rest_s=0.0, max_cpu_share=0.7)
    svc = ControlService(cfg)
    svc.run_here()
    t = svc.timing()
    assert t["cpu_share_max"] > 0.7, t  # the first second spun
    assert t["rest_us"] > 50.0, t  # the guard raised the rest from 0
    assert t["cpu_share"] < 0.72, t  # and the last second ran under the ceiling (aimed 1 % below)
    assert svc.ticks > 0.8 * 500 * cfg.duration_s  # still (close to) 500 Hz meanwhile
