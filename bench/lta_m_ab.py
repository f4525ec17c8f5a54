"""The LTA-M controller tick of another commit against this tree's, in one process.

    python bench/lta_m_ab.py [--base a9a3a07] [--ticks 3000] [--clock wall|thread] [--json PATH]

``lta_control`` of commit ``--base`` is unpacked (``git archive``) into a temporary
directory as the package ``lta_control_base``; both controllers are fed the same state
estimate and sensors every tick (the simulation runs on this tree's commands) and timed
alternately, the order swapped every tick, so that the host's noise (±40 % here) falls
on both alike. Times: ``observe`` (BGS + o_LM), π_LM's forward, ``apply`` (Kalman filter +
loco WBC + set-points), and their sum (the estimator is shared, so not compared).
Medians and p99 in µs; also the largest set-point difference between the two over the
run (rad), which shows whether the change kept the controller's behaviour.
"""

from __future__ import annotations

import argparse
import importlib
import json
import re
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from app.backends.mujoco_sim import MujocoSim  # noqa: E402
from app.learning.evaluate import SHIPPED  # noqa: E402
from lta_control.estimation.state_estimator import EstimatorConfig, StateEstimator  # noqa: E402
from lta_control.gait.gait_table import Gait  # noqa: E402
from lta_control.gait.scheduler import VelocityCommand  # noqa: E402
from lta_control.policies.lta_m_controller import LtaMController, SensorInputs  # noqa: E402
from lta_control.policies.mlp_policy import MlpPolicy  # noqa: E402
from lta_control.types import BaseState  # noqa: E402
from robots import registry  # noqa: E402

_IMPORT = re.compile(r"\blta_control(?=[.\s])")


def unpack_base(commit: str, into: Path) -> None:
    """``lta_control`` at ``commit`` as the package ``lta_control_base`` under ``into``."""
    tar = subprocess.run(
        ["git", "-C", str(ROOT), "archive", commit, "lta_control"], check=True, capture_output=True
    )
    subprocess.run(["tar", "-x", "-C", str(into)], input=tar.stdout, check=True)
    pkg = into / "lta_control_base"
    (into / "lta_control").rename(pkg)
    for f in pkg.rglob("*.py"):
        f.write_text(_IMPORT.sub("lta_control_base", f.read_text()))


def main() -> int:
    p = argparse.ArgumentParser()
    p.add_argument("--base", default="a9a3a07", help="the commit to compare against")
    p.add_argument("--ticks", type=int, default=3000)
    p.add_argument("--clock", choices=("wall", "thread"), default="wall")
    p.add_argument("--json", type=Path)
    a = p.parse_args()
    clock = time.thread_time if a.clock == "thread" else time.perf_counter
    tmp = Path(tempfile.mkdtemp(prefix="lta_m_ab_"))
    try:
        unpack_base(a.base, tmp)
        sys.path.insert(0, str(tmp))
        return run(a, clock)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


def run(a: argparse.Namespace, clock) -> int:
    OC = importlib.import_module("lta_control_base.policies.lta_m_controller")
    OP = importlib.import_module("lta_control_base.policies.mlp_policy")
    OS = importlib.import_module("lta_control_base.gait.scheduler")
    OG = importlib.import_module("lta_control_base.gait.gait_table")
    desc = registry.get("b1_z1")
    new = LtaMController(desc, MlpPolicy.load(SHIPPED))
    old = OC.LtaMController(desc, OP.MlpPolicy.load(SHIPPED))
    q0 = new.frames.home_q()
    sim = MujocoSim(desc, np.concatenate([q0[:7], new.frames.joints_of(q0)]))
    est = StateEstimator(desc, EstimatorConfig())
    est.reset(q0[:3].copy(), q0[3:7].copy())
    ws = BaseState(np.zeros(3), np.zeros(4), np.zeros(3), np.zeros(3))
    p_cmd = new.p_cmd.copy()
    keys = ("observe", "policy", "apply", "tick")
    times: dict[str, dict[str, list[float]]] = {k: {"base": [], "this": []} for k in keys}
    dev = 0.0
    warm = 500
    for k in range(warm + a.ticks):
        on = k > 250  # stand, then trot at 0.5 m/s (as bench/lta_m_tick.py)
        v, g = (0.5, "trot") if on else (0.0, "stand")
        cmds = {
            "this": VelocityCommand(v, 0.0, 0.0, Gait(g)),
            "base": OS.VelocityCommand(v, 0.0, 0.0, OG.Gait(g)),
        }
        m = sim.read()
        e = est.update(m.imu, m.q, m.dq, m.foot_contact)
        ws.position, ws.quat_xyzw, ws.lin_vel, ws.ang_vel = (
            e.base_pos,
            e.base_quat,
            e.base_lin_vel,
            e.base_ang_vel,
        )
        sens = {
            "this": SensorInputs(m.q, m.dq, m.tau, m.foot_contact),
            "base": OC.SensorInputs(m.q, m.dq, m.tau, m.foot_contact),
        }
        ctls = {"this": new, "base": old}
        out = {}
        for name in ("this", "base") if k % 2 else ("base", "this"):
            c = ctls[name]
            t0 = clock()
            o = c.observe(ws, sens[name], cmds[name], p_cmd)
            t1 = clock()
            act = c.policy.act(o)
            t2 = clock()
            out[name] = c.apply(ws, sens[name], act)
            t3 = clock()
            if k >= warm:
                for key, dt in zip(keys, (t1 - t0, t2 - t1, t3 - t2, t3 - t0), strict=True):
                    times[key][name].append(dt * 1e6)
        dev = max(dev, float(np.max(np.abs(out["this"].q - out["base"].q))))
        sim.send(out["this"])
        sim.advance(0.002)
    res: dict = {"base": a.base, "clock": a.clock, "ticks": a.ticks, "max_set_point_difference_rad": dev}
    for key in keys:
        for name in ("base", "this"):
            s = np.asarray(times[key][name])
            med, p99 = float(np.median(s)), float(np.percentile(s, 99))
            res[f"{key}_{name}"] = {"median_us": med, "p99_us": p99}
            print(f"{key:8s} {name:4s} median {med:7.1f} us   p99 {p99:7.1f} us")
    print(f"largest set-point difference this vs base: {dev:.2e} rad")
    if a.json:
        a.json.parent.mkdir(parents=True, exist_ok=True)
        a.json.write_text(json.dumps(res, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
