"""The visual meshes of a robot's URDF, per link, for drawing (the console).

The kinematic URDF and the MJCF are built without visuals (MuJoCo cannot read the
.dae meshes, pinocchio does not need them). Here the same recipe pipeline runs
with the visuals kept, so link names are exactly the processed ones, which are
also the MuJoCo body names (the MJCF keeps one body per URDF link).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from robots import registry
from robots.package_data import resolve_uri
from robots.recipe import process_urdf
from robots.urdf_tools import read_origin

__all__ = ["VisualMesh", "visual_meshes"]


@dataclass(frozen=True)
class VisualMesh:
    """One ``<visual>`` mesh: its link, file, pose and scale in the link frame, colour (0-1 or None)."""

    link: str
    path: Path
    transform: np.ndarray  # (4, 4) link <- mesh, scale included
    rgba: tuple[float, float, float, float] | None


@functools.cache
def visual_meshes(robot: str) -> tuple[VisualMesh, ...]:
    """Every mesh visual of robot ``robot`` (registry name), in URDF order."""
    urdf, *_ = process_urdf(registry.recipe(robot), keep_visuals=True)
    materials = {}
    for m in urdf.root.iter("material"):
        c = m.find("color")
        if m.get("name") and c is not None and c.get("rgba"):
            materials[m.get("name")] = tuple(float(x) for x in c.get("rgba").split())
    out = []
    for link in urdf.root.findall("link"):
        for v in link.findall("visual"):
            mesh = v.find("geometry/mesh")
            if mesh is None or not mesh.get("filename"):
                continue
            p, R = read_origin(v)
            scale = np.array([float(x) for x in (mesh.get("scale") or "1 1 1").split()])
            T = np.eye(4)
            T[:3, :3] = R * scale  # columns scaled: x_link = R diag(s) x_mesh + p
            T[:3, 3] = p
            mat = v.find("material")
            rgba = None
            if mat is not None:
                c = mat.find("color")
                if c is not None and c.get("rgba"):
                    rgba = tuple(float(x) for x in c.get("rgba").split())
                else:
                    rgba = materials.get(mat.get("name"))
            out.append(VisualMesh(link.get("name"), resolve_uri(mesh.get("filename")), T, rgba))
    return tuple(out)
