"""The serve loop in-process on real MuJoCo physics: what holds on any host.

How fast the loop runs, its CPU share and how far the guard lowers it are measured
in ``bench/serve_guard.py``, not asserted here.
"""

from __future__ import annotations

from app.serve.service import ControlService, ServeConfig


def test_a_spinning_loop_over_its_ceiling_gets_a_longer_rest():
    """Rest 0 and a ceiling of 2 %: a loop that spins through its slack uses far more than
    2 % of a CPU on any host, so after its first 500-tick window the guard must have
    lengthened the rest; the loop stops after a fixed number of ticks, not of seconds."""
    cfg = ServeConfig(rest_s=0.0, max_cpu_share=0.02, max_ticks=1200)
    svc = ControlService(cfg)
    svc.run_here()
    t = svc.timing()
    assert svc.ticks == 1200
    assert t["cpu_share_max"] > 0.02, t
    assert t["rest_us"] > 0.0, t
