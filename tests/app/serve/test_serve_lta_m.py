"""``serve --config`` with ``[teleop] ts4_locomotion = "lta-m"``: the serve loop (in-process,
real MuJoCo, paced to the wall clock, not real-time scheduled) walks TS4 with π_LM from
the console's virtual hands and comes back to TS0 on four feet."""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from app.commands import serve
from app.serve.service import ControlService
from lta_control.teleop.lta_m_walk import LtaMWalk
from tests.serve_helpers import wait_until


def test_serve_ts4_walks_with_pi_lm_from_the_virtual_hands(tmp_path: Path):
    f = tmp_path / "serve.toml"
    f.write_text('realtime = false\n[teleop]\nts4_gait = "trot"\nts4_locomotion = "lta-m"\n')
    parser = argparse.ArgumentParser()
    serve.add_parser(parser.add_subparsers(dest="command"))
    cfg = serve.load_serve_config(parser.parse_args(["serve", "--config", str(f)]))
    svc = ControlService(cfg)

    def snap():
        try:
            return svc.snapshot()
        except AssertionError:  # nothing published yet
            return None

    svc.start()
    try:
        s0 = wait_until(snap, "the first snapshot")
        x0, hand0 = float(s0.base_pos[0]), np.array(s0.hand)
        svc.submit("codes", ("11111", "10110"))  # (left, right), Table 3.1: TS4
        wait_until(lambda: snap().strategy == "TS4", "TS4")
        assert isinstance(svc.ctl.strategy, LtaMWalk)
        svc.submit("hand", (hand0 + np.array([0.3, 0.0, 0.0]), np.eye(3)))  # 0.29 m/s forward
        wait_until(lambda: snap().base_pos[0] - x0 > 0.3, "the base 0.3 m forward", timeout=60.0)
        assert snap().base_pos[2] > 0.35
        svc.submit("hand", (hand0, np.eye(3)))
        svc.submit("codes", ("00000", "00000"))
        wait_until(lambda: snap().strategy == "TS0", "TS0 after the walk", timeout=60.0)
        s = snap()
        assert s.base_pos[2] > 0.35 and all(s.contacts), s.contacts
        assert s.qp_failures == 0, s.last_error
    finally:
        svc.stop()
