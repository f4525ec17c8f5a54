"""Real-time loop of ``lta-console serve``, with and without a browser on the console.

    python bench/serve_loop.py [--seconds 60] [--runs 1] [--robot b1_z1] [--json out/bench_serve_loop.json]

Starts the service as a subprocess replaying the shipped sample clip (so the loop
runs the real strategies, QP included, and the UI has motion to draw), once with no
browser and once with headless Debian Chromium connected, and reads its status endpoint:
loop rate, missed 2 ms deadlines, per-tick work and wake-up lateness (median, p99,
max, over the service's last 30000 ticks), and the console's redraw rate.

Misses are also sorted by cause, over the service's last 64: ``descheduled`` (the
tick's wall time exceeds the loop thread's CPU time by > 0.3 ms), ``slow`` (the tick
used > 1.5 ms of CPU), ``carried`` (the tick woke > 0.5 ms late, behind an earlier
stall). ``steal_ms`` is /proc/stat's steal time per CPU over the run: time the host
gave our vCPU to something else (a VM's noise floor that no guest setting removes).
``cpu_share_max`` is the loop thread's largest CPU share over a second (SCHED_FIFO is
throttled above 95 %) and ``rest_us`` the per-tick rest its guard settled on.

The host's share of noise drifts over minutes, so ``--runs N`` repeats each case N times,
interleaved (no browser, browser, no browser, ...), and reports the median per case.
"""

from __future__ import annotations

import argparse
import json
import signal
import statistics
import time
import urllib.request
from pathlib import Path

from serve_proc import start_serve, write_json

REPO = Path(__file__).resolve().parents[1]
CLIP = REPO / "recordings" / "sample_all_strategies.bvh"


def _state(port: int) -> dict:
    with urllib.request.urlopen(f"http://127.0.0.1:{port}/state", timeout=5) as r:
        return json.loads(r.read())


def _steal_ms() -> dict[str, float]:
    """Per-CPU steal time (ms) from /proc/stat: time the host ran something else on our vCPU."""
    out = {}
    try:
        hz = 100.0  # USER_HZ
        for line in Path("/proc/stat").read_text().splitlines():
            f = line.split()
            if f[0].startswith("cpu") and f[0] != "cpu" and len(f) > 8:
                out[f[0]] = int(f[8]) * 1000.0 / hz
    except OSError:
        pass
    return out


def _miss_causes(misses: list[dict]) -> dict[str, int]:
    """Sort missed ticks: descheduled (wall work exceeds the thread's CPU time by > 0.3 ms:
    the loop was not running), slow (it ran, > 1.5 ms of CPU), or carried (the tick woke
    late after an earlier miss)."""
    c = {"descheduled": 0, "slow": 0, "carried": 0, "other": 0}
    for m in misses:
        if m["work_us"] - m["work_cpu_us"] > 300:
            c["descheduled"] += 1
        elif m["work_cpu_us"] > 1500:
            c["slow"] += 1
        elif m["late_us"] > 500:
            c["carried"] += 1
        else:
            c["other"] += 1
    return c


def run(seconds: float, robot: str, with_browser: bool, config: Path | None = None) -> dict:
    extra = ["--config", str(config)] if config is not None else []
    proc, port, sport = start_serve("--robot", robot, "--mocap", f"replay:{CLIP}", *extra, timeout_s=60)
    driver = None
    try:
        if with_browser:
            from selenium import webdriver
            from selenium.webdriver.chrome.service import Service

            opts = webdriver.ChromeOptions()
            opts.binary_location = "/usr/bin/chromium"
            for a in ("--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
                      "--window-size=1000,700"):  # fmt: skip
                opts.add_argument(a)
            driver = webdriver.Chrome(options=opts, service=Service("/usr/bin/chromedriver"))
            driver.get(f"http://127.0.0.1:{port}")
            t_end = time.monotonic() + 30
            while _state(sport)["clients"] < 1:
                if time.monotonic() > t_end:
                    raise RuntimeError("the browser never connected")
                time.sleep(0.1)
        a = _state(sport)
        steal0 = _steal_ms()
        ui = []
        t0 = time.monotonic()
        while time.monotonic() - t0 < seconds:
            time.sleep(1.0)
            ui.append(_state(sport)["ui_hz"])
        b = _state(sport)
        steal1 = _steal_ms()
    finally:
        if driver is not None:
            driver.quit()
        proc.send_signal(signal.SIGINT)
        proc.wait(10)
    ticks = b["ticks"] - a["ticks"]
    recent = b["timing"].get("recent_misses", [])
    # periods the loop skipped after a stall (each also counted in deadline_misses)
    skipped = b["timing"].get("skipped_periods", 0) - a["timing"].get("skipped_periods", 0)
    misses = b["deadline_misses"] - a["deadline_misses"]
    ui_sorted = sorted(ui[1:] or ui)
    return {
        "browser": with_browser,
        "seconds": seconds,
        "ticks": ticks,
        "loop_hz": ticks / seconds,
        "deadline_misses": misses,
        "skipped_periods": skipped,
        "miss_fraction": misses / max(ticks + skipped, 1),  # over 2 ms periods, run or skipped
        "ui_hz_median": ui_sorted[len(ui_sorted) // 2],
        "ui_hz_min": ui_sorted[0],
        "timing": b["timing"],
        "clients": b["clients"],
        # the service keeps its last 64 misses; causes over those of this run
        "miss_causes": _miss_causes(recent[-min(misses, 64) :] if misses else []),
        "steal_ms": {k: steal1[k] - v for k, v in steal0.items() if k in steal1},
    }


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seconds", type=float, default=60.0)
    ap.add_argument("--robot", default="b1_z1")
    ap.add_argument("--json", type=Path)
    ap.add_argument("--config", type=Path, help="ServeConfig TOML passed to serve (e.g. spin_s)")
    ap.add_argument("--browser", choices=("both", "no", "yes"), default="both")
    ap.add_argument("--runs", type=int, default=1, help="repeat each case, interleaved")
    args = ap.parse_args(argv)
    out = []
    modes = {"both": (False, True), "no": (False,), "yes": (True,)}[args.browser]
    for i in range(args.runs):
        for with_browser in modes:
            r = run(args.seconds, args.robot, with_browser, args.config)
            r["run"] = i
            out.append(r)
            w, late, t = r["timing"]["work_us"], r["timing"]["late_us"], r["timing"]
            print(
                f"run {i} browser={'yes' if with_browser else 'no ':3}  loop {r['loop_hz']:6.1f} Hz  "
                f"misses {r['deadline_misses']}/{r['ticks']} ({100 * r['miss_fraction']:.3f} %)  "
                f"work med/p99/max {w['median']:.0f}/{w['p99']:.0f}/{w['max']:.0f} µs  "
                f"late med/p99 {late['median']:.0f}/{late['p99']:.0f} µs  "
                f"UI {r['ui_hz_median']:.1f} Hz (min {r['ui_hz_min']:.1f})  "
                f"CPU share max {t.get('cpu_share_max', 0):.3f}, rest {t.get('rest_us', 0):.0f} µs  "
                f"miss causes {r['miss_causes']}  steal {r['steal_ms']} ms",
                flush=True,
            )
    summary = {}
    for with_browser in modes:
        fr = sorted(r["miss_fraction"] for r in out if r["browser"] == with_browser)
        ui = sorted(r["ui_hz_median"] for r in out if r["browser"] == with_browser)
        key = "browser" if with_browser else "no_browser"
        summary[key] = {
            "runs": len(fr),
            "miss_fraction_median": statistics.median(fr),
            "miss_fraction_min": fr[0],
            "miss_fraction_max": fr[-1],
            "runs_under_0.1%": sum(f < 0.001 for f in fr),
            "ui_hz_median_min": ui[0],
        }
        s = summary[key]
        print(
            f"{key}: {s['runs']} runs, misses median {100 * s['miss_fraction_median']:.3f} % "
            f"(min {100 * fr[0]:.3f}, max {100 * fr[-1]:.3f}; {s['runs_under_0.1%']} under 0.1 %)"
        )
    write_json(args.json, {"runs": out, "summary": summary})
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
