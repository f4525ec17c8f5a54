"""Load a recorded dataset with LeRobot 0.6.1's own reader and iterate every frame.

Run by ``make lerobot-check`` in its separate venv (``out/lerobot-venv``, Python >= 3.12,
``lerobot==0.6.1 --no-deps`` plus its dataset requirements but not its torch / numpy /
torchvision pins), never by ``make test``: LeRobot is not a dependency of the project.

    out/lerobot-venv/bin/python scripts/lerobot_check.py DIR [--json OUT.json]

Exits non-zero on the first frame that does not load or does not match info.json.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("root", type=Path)
    ap.add_argument("--json", type=Path)
    args = ap.parse_args()
    t0 = time.perf_counter()
    import lerobot
    from lerobot.datasets.lerobot_dataset import LeRobotDataset

    t_import = time.perf_counter() - t0
    ds = LeRobotDataset("local/lta-console-check", root=args.root, video_backend="pyav")
    info = json.loads((args.root / "meta/info.json").read_text())
    feats = info["features"]
    videos = [k for k, f in feats.items() if f["dtype"] == "video"]
    n = len(ds)
    if n != info["total_frames"] or ds.num_episodes != info["total_episodes"]:
        print(f"lerobot-check: {n} frames / {ds.num_episodes} episodes, info.json says "
              f"{info['total_frames']} / {info['total_episodes']}", file=sys.stderr)  # fmt: skip
        return 1
    t1 = time.perf_counter()
    for i in range(n):
        item = ds[i]
        for k in videos:
            h, w, c = feats[k]["shape"]
            if (
                tuple(item[k].shape) != (c, h, w)
                or not 0.0 <= float(item[k].min()) <= float(item[k].max()) <= 1.0
            ):
                print(f"lerobot-check: frame {i} {k}: shape {tuple(item[k].shape)}", file=sys.stderr)
                return 1
        for k, f in feats.items():
            if (
                f["dtype"] != "video"
                and k in item
                and f["shape"] != [1]
                and list(item[k].shape) != f["shape"]
            ):
                print(
                    f"lerobot-check: frame {i} {k}: shape {list(item[k].shape)}, expected {f['shape']}",
                    file=sys.stderr,
                )
                return 1
        if (
            int(item["index"]) != i
            or abs(float(item["timestamp"]) - int(item["frame_index"]) / info["fps"]) > 1e-6
        ):
            print(
                f"lerobot-check: frame {i}: index {int(item['index'])}, timestamp {float(item['timestamp'])}",
                file=sys.stderr,
            )
            return 1
    result = {
        "lerobot": lerobot.__version__,
        "root": str(args.root),
        "episodes": ds.num_episodes,
        "frames": n,
        "video_keys": videos,
        "tasks": sorted(ds.meta.tasks.index.tolist()),
        "first_task": item["task"] if n else None,
        "import_s": round(t_import, 2),
        "iterate_s": round(time.perf_counter() - t1, 2),
    }
    print(json.dumps(result, indent=2))
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(result, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
