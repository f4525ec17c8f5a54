"""Strategies keep their Table 3.1 promises from every posture the others leave (issue 31):
the sample clip, the two regression sessions and a few drawn sessions, replayed in MuJoCo
with :class:`app.replay.promises.PromiseChecker` watching every tick, default TeleopConfig.
"""

from __future__ import annotations

import multiprocessing as mp
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import pytest
from operator_session_clips import FUZZ_SEEDS, LOWERED_THEN_FOOT, SIDEWAYS_THEN_TS0

from app.replay.promises import EpisodeFacts, SessionOutcome, check_session
from lta_control.teleop.config import TeleopConfig
from recordings.make_sample_clip import write_sample_clip
from recordings.operator_sessions import write_session

CLEARANCE = TeleopConfig().foot_clearance


def _regression(path: Path, name: str) -> SessionOutcome:
    write_sample_clip(path, {"lowered": LOWERED_THEN_FOOT, "sideways": SIDEWAYS_THEN_TS0}[name])
    return check_session(path, "b1_z1")


def _drawn(path: Path, seed: int) -> SessionOutcome:
    write_session(path, seed)
    return check_session(path, "b1_z1")


@pytest.fixture(scope="module")
def sessions(tmp_path_factory) -> dict:
    """name -> SessionOutcome: the two regression clips and FUZZ_SEEDS, two at a time."""
    d = tmp_path_factory.mktemp("sessions")
    with ProcessPoolExecutor(max_workers=2, mp_context=mp.get_context("spawn")) as pool:
        futures = {n: pool.submit(_regression, d / f"{n}.bvh", n) for n in ("lowered", "sideways")}
        futures |= {f"seed{s}": pool.submit(_drawn, d / f"seed{s}.bvh", s) for s in FUZZ_SEEDS}
        return {n: f.result() for n, f in futures.items()}


def _episodes(out: SessionOutcome, prefix: str) -> list[EpisodeFacts]:
    return [e for e in out.episodes if e.strategy.startswith(prefix)]


def _clean(out: SessionOutcome) -> None:
    r = out.report
    assert not r["fell"] and r["joint_limit_violations"] == 0 and r["qp_failures"] == 0
    assert out.broken == (), out.broken


def test_sample_clip_every_strategy_does_what_it_promises(sample_promises) -> None:
    # Labels are not enough: TS3a-d each lift their foot, TS2a moves the base down as the
    # hand asks (5 cm), TS5 brings the robot home, nothing breaks a promise.
    out = sample_promises["b1_z1"]
    _clean(out)
    ts3 = _episodes(out, "TS3")
    assert [e.strategy for e in ts3] == ["TS3a", "TS3b", "TS3c", "TS3d"]
    assert all(e.foot_rise_m > 0.8 * CLEARANCE and e.gave_up is None for e in ts3), ts3
    (ts2a,) = _episodes(out, "TS2a")
    assert ts2a.base_dz_min_m < -0.03
    (ts5,) = _episodes(out, "TS5")
    assert ts5.not_home is None
    assert out.report["give_ups"]["count"] == 0


@pytest.mark.parametrize("robot", ["go2_z1", "anymal_kinova"])
def test_sample_clip_keeps_its_promises_on_the_other_robots(sample_promises, robot) -> None:
    out = sample_promises[robot]
    assert not out.report["fell"] and out.report["qp_failures"] == 0
    assert all(e.foot_rise_m > 0.5 * CLEARANCE or e.gave_up for e in _episodes(out, "TS3"))
    kinds = {(b.strategy, b.kind) for b in out.broken}
    assert not {k for k in kinds if k[1] in ("no_lift", "com_outside", "ts0_slow", "not_home")}, out.broken


def test_ts3_lifts_its_foot_from_the_lowered_tilted_base_ts2a_leaves(sessions) -> None:
    out = sessions["lowered"]
    _clean(out)
    (ts2a,) = _episodes(out, "TS2a")
    assert ts2a.base_dz_min_m < -0.025  # the base went down with the hand
    (ts3a,) = _episodes(out, "TS3a")
    assert ts3a.foot_rise_m > 0.8 * CLEARANCE and ts3a.gave_up is None
    (ts5,) = _episodes(out, "TS5")
    assert ts5.not_home is None  # level and at its height again, arm home


def test_ts0_stops_ts2b_stepping_and_the_halted_ee_holds_in_the_world(sessions) -> None:
    out = sessions["sideways"]
    _clean(out)
    (ts2b,) = _episodes(out, "TS2b")
    assert ts2b.stepped  # the sideways hand made it step ...
    assert ts2b.ee_moved_m < 0.03  # ... with the EE halted in the world through the steps
    lat = out.report["ts0_latency_s"]
    assert lat["count"] >= 1 and lat["max"] <= 1.0
    # the operator's TS0 came at 7.5 s (+0.25 s debounce): TS2b is gone by 8.75 s, and TS3c,
    # gestured at 10.5 s, starts then and lifts its foot
    ts2b_exit = next(s["t_exit"] for s in out.report["strategies"] if s["name"] == "TS2b")
    assert ts2b_exit <= 8.75
    (ts3c,) = _episodes(out, "TS3c")
    assert ts3c.t0 < 11.0 and ts3c.foot_rise_m > 0.8 * CLEARANCE


@pytest.mark.parametrize("seed", FUZZ_SEEDS)
def test_a_drawn_operator_session_breaks_no_promise(sessions, seed) -> None:
    out = sessions[f"seed{seed}"]
    _clean(out)
    assert all(v <= 1.0 for v in out.report["ts0_latency_s"]["values"])
    for e in _episodes(out, "TS3"):  # each TS3 lifts its foot or names why not (or was left early)
        assert e.foot_rise_m > 0.5 * CLEARANCE or e.gave_up or e.t1 - e.t0 < 5.0, e
