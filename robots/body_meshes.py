"""URDF visual meshes merged per MuJoCo body and decimated for the viewers (the browser
console, Rerun).

The B1's meshes alone have ~1 M triangles (trunk 250 k); a GPU-less browser would
crawl. Each body's visuals are merged in the body frame and reduced by quadric
decimation (fast-simplification, through trimesh) to ``max_faces`` triangles,
then cached under ``~/.cache/lta-console/meshes`` (keyed by the files' paths,
sizes and mtimes and the face budget): the first start of a robot takes a few
seconds, later ones read one .npz. A mesh that does not load (missing file, no
COLLADA reader) is skipped, and its body is drawn from primitives instead.
"""

from __future__ import annotations

import hashlib
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import trimesh

from robots.visuals import visual_meshes

__all__ = ["BodyMesh", "body_meshes"]

_CACHE = Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache")) / "lta-console" / "meshes"
_GREY = (0.62, 0.64, 0.68)


@dataclass(frozen=True)
class BodyMesh:
    vertices: np.ndarray  # (V, 3) float32, body frame, m
    faces: np.ndarray  # (F, 3) int32
    rgb: tuple[int, int, int]


def _key(robot: str, files: list[Path], max_faces: int) -> str:
    h = hashlib.sha1(f"{robot}:{max_faces}:v2".encode())
    for f in sorted(set(files)):
        st = f.stat()
        h.update(f"{f}:{st.st_size}:{st.st_mtime_ns}".encode())
    return h.hexdigest()[:16]


def body_meshes(
    robot: str, body_names: list[str], max_faces: int = 1500
) -> tuple[dict[int, BodyMesh], list[str]]:
    """Per MuJoCo body index (``body_names[i]`` = URDF link name) its merged, decimated visual mesh.

    Returns the meshes and a list of problems (files that did not load), for the log.
    """
    visuals = [v for v in visual_meshes(robot) if v.link in body_names]
    problems: list[str] = []
    present = [v for v in visuals if v.path.is_file()]
    problems += [f"{v.path}: missing" for v in visuals if not v.path.is_file()]
    cache = _CACHE / f"{robot}-{_key(robot, [v.path for v in present], max_faces)}.npz"
    if cache.is_file():
        try:
            with np.load(cache, allow_pickle=False) as z:
                out = {}
                for name in z["names"]:
                    b = body_names.index(str(name))
                    rgb = z[f"{name}/rgb"]
                    out[b] = BodyMesh(z[f"{name}/v"], z[f"{name}/f"], (int(rgb[0]), int(rgb[1]), int(rgb[2])))
                return out, problems
        except (OSError, KeyError, ValueError):
            pass  # rebuild below
    parts: dict[str, list[trimesh.Trimesh]] = {}
    colours: dict[str, tuple[float, float, float]] = {}
    for v in present:
        try:
            m = trimesh.load(v.path, force="mesh")
        except Exception as exc:  # a reader missing or a broken file: primitives for that body
            problems.append(f"{v.path}: {type(exc).__name__}: {exc}")
            continue
        if not isinstance(m, trimesh.Trimesh) or len(m.faces) == 0:
            problems.append(f"{v.path}: no triangles")
            continue
        m.apply_transform(v.transform)
        parts.setdefault(v.link, []).append(m)
        if v.rgba is not None and v.link not in colours:
            colours[v.link] = v.rgba[:3]
    out: dict[int, BodyMesh] = {}
    store: dict[str, np.ndarray] = {}
    for link, meshes in parts.items():
        merged = trimesh.util.concatenate(meshes)
        # COLLADA exports duplicate every corner per face: merge first, or the decimation
        # cannot collapse edges and tears the surface apart.
        merged.merge_vertices()
        if len(merged.faces) > max_faces:
            try:
                merged = merged.simplify_quadric_decimation(face_count=max_faces)
            except Exception as exc:  # fast-simplification missing: send the full mesh
                problems.append(f"{link}: not decimated ({exc})")
        rgb = tuple(int(255 * c) for c in colours.get(link, _GREY))
        bm = BodyMesh(
            np.asarray(merged.vertices, dtype=np.float32), np.asarray(merged.faces, dtype=np.int32), rgb
        )
        out[body_names.index(link)] = bm
        store[f"{link}/v"], store[f"{link}/f"], store[f"{link}/rgb"] = bm.vertices, bm.faces, np.array(rgb)
    if out:
        try:
            cache.parent.mkdir(parents=True, exist_ok=True)
            tmp = cache.with_name(f"{cache.stem}.{os.getpid()}.tmp.npz")  # several consoles may build it
            np.savez_compressed(tmp, names=np.array(list(parts)), **store)
            tmp.replace(cache)
        except OSError as exc:
            problems.append(f"mesh cache {cache}: {exc}")
    return out, problems
