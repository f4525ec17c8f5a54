"""Finding and removing a partial episode (a recording killed mid-episode).

``meta/info.json``'s ``total_episodes`` is the commit point (``layout``): files of episode
indices at or beyond it, and files still under a partial name, belong to no committed
episode. The tasks table and ``meta/stats.json`` are rebuilt from the committed episodes,
since a kill may have fallen after they were rewritten and before info.json was.
"""

from __future__ import annotations

from pathlib import Path

import pyarrow.parquet as pq

from app.dataset import layout, stats, tables


def stray_files(root: Path, total_episodes: int) -> list[Path]:
    """Files of no committed episode, sorted."""
    out: set[Path] = set()
    for sub in ("data", "videos", "meta/episodes", "mocap", "meta"):
        base = root / sub
        if not base.is_dir():
            continue
        for p in base.rglob("*"):
            if not p.is_file():
                continue
            if layout.PARTIAL in p.name:
                out.add(p)
            elif sub == "mocap" and p.name.startswith("episode-"):
                if int(p.stem.split("-")[1]) >= total_episodes:
                    out.add(p)
            elif (
                sub in ("data", "videos", "meta/episodes")
                and p.parent.name.startswith("chunk-")
                and layout.episode_of(p) >= total_episodes
            ):
                out.add(p)
    return sorted(out)


def episode_stats(root: Path, episode: int) -> dict:
    """The per-episode stats stored in its meta/episodes row."""
    t = pq.read_table(layout.episodes_file(root, episode))
    out: dict[str, dict] = {}
    for name in t.column_names:
        if name.startswith("stats/"):
            feat, stat = name[len("stats/") : name.rindex("/")], name[name.rindex("/") + 1 :]
            out.setdefault(feat, {})[stat] = t.column(name)[0].as_py()
    return stats.from_json(out)


def committed_tasks(root: Path, n_tasks: int) -> list[str]:
    t = pq.read_table(root / layout.TASKS).to_pydict()
    by_index = dict(zip(t["task_index"], t["task"], strict=True))
    return [by_index[i] for i in range(n_tasks)]


def remove_partial(root: Path) -> list[str]:
    """Delete every file of no committed episode and rebuild tasks and stats from the
    committed ones; returns what was removed (relative paths), empty if nothing was."""
    info = layout.read_json(root / layout.INFO)
    n = int(info["total_episodes"])
    removed = []
    for p in stray_files(root, n):
        p.unlink()
        removed.append(str(p.relative_to(root)))
    if removed:
        if n > 0:
            tasks = committed_tasks(root, int(info["total_tasks"]))
            layout.write_bytes(root / layout.TASKS, tables.parquet_bytes(tables.tasks_table(tasks)))
            agg = stats.aggregate([episode_stats(root, e) for e in range(n)])
            layout.write_json(root / layout.STATS, stats.to_json(agg))
        else:
            (root / layout.TASKS).unlink(missing_ok=True)
            (root / layout.STATS).unlink(missing_ok=True)
    return removed
