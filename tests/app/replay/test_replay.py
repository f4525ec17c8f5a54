"""Closed-loop replays of the shipped sample clip in MuJoCo (issue: teleoperation core).

Each replay runs the whole clip (83 s of mocap) through the controller at 500 Hz and
MuJoCo at 1 kHz, ~30 s of wall time per robot here. Thresholds are the issue's.
"""

from __future__ import annotations

import csv
import json
import math
import subprocess
import sys
from pathlib import Path

import pytest

from app.replay.run import ReplayConfig, run_replay

REPO = Path(__file__).resolve().parents[3]
CLIP = REPO / "recordings" / "sample_all_strategies.bvh"
MOCAP = REPO.parent / "shared" / "mocap"
ORDER = ["TS1a", "TS1b", "TS1c", "TS2a", "TS2b", "TS3a", "TS3b", "TS3c", "TS3d", "TS4", "TS5"]
# Strategies whose feet stand still; in TS2b (automatic steps) and TS4 (crawl) the
# stance set changes every step and a sphere foot's centre moves as the shank turns.
STILL = ["TS1a", "TS1b", "TS1c", "TS2a", "TS3a", "TS3b", "TS3c", "TS3d", "TS5"]
# The issue's column list, written out independently of app.replay.metrics.TRACE_COLUMNS on
# purpose: importing it would make the header check compare the code with itself.
TRACE_COLUMNS = [
    "t",
    "strategy",
    "ee_x",
    "ee_y",
    "ee_z",
    "base_x",
    "base_y",
    "base_z",
    "base_roll",
    "base_pitch",
    "base_yaw",
    "fl_x",
    "fl_y",
    "fl_z",
    "fr_x",
    "fr_y",
    "fr_z",
    "rl_x",
    "rl_y",
    "rl_z",
    "rr_x",
    "rr_y",
    "rr_z",
    "com_x",
    "com_y",
    "com_z",
]


@pytest.fixture(scope="module")
def b1(b1_sample_replay) -> tuple[dict, Path]:
    return b1_sample_replay


def visited(report: dict) -> list[str]:
    return [s["name"] for s in report["strategies"] if s["name"] != "TS0"]


def test_b1_z1_visits_every_strategy_in_order_and_stands(b1):
    r, _ = b1
    assert visited(r) == ORDER
    assert r["fell"] is False
    assert r["joint_limit_violations"] == 0
    assert r["qp_failures"] == 0
    assert r["mocap"]["invalid_frames"] == 0 and r["mocap"]["frames"] > 4000


def test_b1_z1_tracking_drift_and_balance_within_issue_limits(b1):
    r, _ = b1
    assert r["ee_tracking_error_mm"]["median"] <= 10.0
    by = r["stance_foot_drift_mm"]["by_strategy"]
    assert max(by[s] for s in STILL if not s.startswith("TS3")) <= 5.0, by
    # TS3 runs without the stance-shank holds (issue 31: they stalled its CoM shift), so its
    # ball feet roll under the shifting body like the stepping strategies' do; the slip below
    # is what must stay small.
    assert max(by[s] for s in STILL if s.startswith("TS3")) <= 20.0, by
    # While stepping the body travels over the stance feet and their shanks turn by
    # ~0.2 rad: a sphere foot then rolls and its centre moves ~r·0.2 without sliding.
    # What must stay small there is the slip (centre motion less rolling).
    assert max(by["TS2b"], by["TS4"]) <= 20.0, by
    slip = r["stance_foot_slip_mm"]["by_strategy"]
    assert max(slip.values()) <= 5.0, slip
    # measured in the world from where each strategy first held the EE: TS2b's automatic
    # steps (the body swaying over its feet, the arm's PD lagging) are allowed more
    halted = r["halted_ee_drift_mm"]["by_strategy"]
    assert max(v for k, v in halted.items() if k != "TS2b") <= 20.0, halted
    assert halted["TS2b"] <= 50.0, halted
    assert r["com_margin_mm"]["min"] > 0.0
    assert r["auto_steps"] >= 1


def test_b1_z1_report_and_trace_carry_the_documented_fields(b1):
    r, trace = b1
    for key in ("robot", "clip", "ticks", "tick_us", "qp_solve_us", "deadline_misses", "realtime_factor"):
        assert key in r
    assert r["robot"] == "b1_z1"
    assert r["ticks"] == round(r["sim_time_s"] / 0.002)  # every 2 ms controller tick was run
    # deadline_misses: the ticks over the 2 ms period, so as many as the ticks' order
    # statistics say are over it (numpy's linear quantile q lies between the sorted values at
    # floor and ceil of q·(n - 1)): over 2 ms, every tick from ceil on is; not, none before
    n, misses = r["ticks"], r["deadline_misses"]
    for q, v in ((0.5, r["tick_us"]["median"]), (0.99, r["tick_us"]["p99"])):
        h = q * (n - 1)
        if v > 0.002 * 1e6:
            assert misses >= n - math.ceil(h), (q, v, misses, n)
        else:
            assert misses <= n - 1 - math.floor(h), (q, v, misses, n)
    # the QP (assembly + solve) is a span inside each tick, so its order statistics are too
    assert 0 < r["qp_solve_us"]["median"] <= r["tick_us"]["median"]
    assert r["qp_solve_us"]["p99"] <= r["tick_us"]["p99"]
    json.dumps(r)  # serialisable
    with trace.open() as f:
        rows = csv.reader(f)
        header = next(rows)
        first = next(rows)
        n = 1 + sum(1 for _ in rows)
    assert header == TRACE_COLUMNS
    assert n == r["ticks"]
    assert first[1] == "TS0" and float(first[7]) > 0.3  # base height, m


@pytest.mark.parametrize("robot", ["go2_z1", "anymal_kinova"])
def test_other_robots_replay_the_same_clip_without_falls(robot, sample_replays):
    r = sample_replays[robot][0]
    assert r["fell"] is False
    assert r["joint_limit_violations"] == 0
    assert "TS3a" in visited(r) and "TS4" in visited(r)


def test_direct_baseline_falls_when_a_foot_lifts_without_a_com_shift():
    """Thesis Fig. 3.5: EE-only IK, no whole-body tasks or constraints."""
    r = run_replay(ReplayConfig(CLIP, robot="b1_z1", controller="direct", duration_s=45.0))
    assert r["fell"] is True
    ts3a = next(s for s in r["strategies"] if s["name"] == "TS3a")
    assert ts3a["t_enter"] <= r["fell_at_s"] <= ts3a["t_exit"]


def _cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "app.cli", *args], cwd=REPO, capture_output=True, text=True, timeout=120
    )


def test_cli_refuses_a_hand_only_clip_with_a_reason():
    clip = MOCAP / "manipnet_teapot3_rightHand.bvh"
    p = _cli("replay", str(clip), "--headless")
    assert p.returncode != 0
    assert "hips" in p.stderr.lower() or "hip" in p.stderr.lower(), p.stderr
    assert "Traceback" not in p.stderr


def test_cli_names_file_and_line_of_a_broken_bvh_header(tmp_path):
    bad = tmp_path / "broken.bvh"
    lines = CLIP.read_text().splitlines()
    i = next(k for k, line in enumerate(lines) if "CHANNELS" in line and k > 5)
    lines[i] = lines[i].replace("CHANNELS", "CHANNELS x")
    bad.write_text("\n".join(lines) + "\n")
    p = _cli("replay", str(bad), "--headless")
    assert p.returncode != 0
    assert f"{bad}:{i + 1}" in p.stderr, p.stderr
    assert "Traceback" not in p.stderr


def test_cli_counts_and_skips_a_malformed_motion_frame(tmp_path):
    bad = tmp_path / "one_bad_frame.bvh"
    lines = CLIP.read_text().splitlines()
    motion = lines.index("MOTION")
    lines[motion + 5] = "1.0 2.0 not-a-number"
    bad.write_text("\n".join(lines[: motion + 60]) + "\n")
    out = tmp_path / "r.json"
    p = _cli("replay", str(bad), "--headless", "--report", str(out))
    assert p.returncode == 0, p.stderr
    r = json.loads(out.read_text())
    assert r["mocap"]["invalid_frames"] == 1 and r["mocap"]["frames"] > 50
    assert r["fell"] is False


def test_cli_replay_writes_its_report(tmp_path):
    out = tmp_path / "r.json"
    p = _cli("replay", str(CLIP), "--headless", "--duration", "2", "--report", str(out))
    assert p.returncode == 0, p.stderr
    r = json.loads(out.read_text())
    assert r["robot"] == "b1_z1" and r["ticks"] == 1000 and r["fell"] is False
