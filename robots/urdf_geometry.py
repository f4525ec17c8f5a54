"""URDF geometry helpers: RPY <-> rotation matrices, <origin> and <inertial> elements,
STL vertices, inertia checks and the equivalent box of an inertia (SI units)."""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from collections.abc import Iterable
from pathlib import Path

import numpy as np

from robots.errors import RobotDataError


def rpy_to_matrix(rpy: Iterable[float]) -> np.ndarray:
    """URDF fixed-axis roll-pitch-yaw: ``R = Rz(yaw) Ry(pitch) Rx(roll)``."""
    r, p, y = rpy
    cr, sr, cp, sp, cy, sy = math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), math.sin(y)
    return np.array(
        [
            [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
            [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
            [-sp, cp * sr, cp * cr],
        ]
    )


def matrix_to_rpy(R: np.ndarray) -> tuple[float, float, float]:
    """Inverse of :func:`rpy_to_matrix` (pitch in [-π/2, π/2])."""
    pitch = math.atan2(-R[2, 0], math.hypot(R[0, 0], R[1, 0]))
    if abs(math.cos(pitch)) < 1e-9:  # gimbal lock: put everything in yaw
        return 0.0, pitch, math.atan2(-R[0, 1], R[1, 1])
    return math.atan2(R[2, 1], R[2, 2]), pitch, math.atan2(R[1, 0], R[0, 0])


def _floats(text: str | None, n: int = 3, default: float = 0.0) -> np.ndarray:
    if text is None:
        return np.full(n, default)
    vals = [float(v) for v in text.split()]
    if len(vals) != n:
        raise RobotDataError(f"expected {n} numbers, got {text!r}")
    return np.array(vals)


def _fmt(values: Iterable[float]) -> str:
    return " ".join(repr(float(v)) for v in values)  # shortest exact round trip


def read_origin(elem: ET.Element) -> tuple[np.ndarray, np.ndarray]:
    """``(xyz, R)`` of the ``<origin>`` child of ``elem`` (identity when absent)."""
    o = elem.find("origin")
    if o is None:
        return np.zeros(3), np.eye(3)
    return _floats(o.get("xyz")), rpy_to_matrix(_floats(o.get("rpy")))


def write_origin(elem: ET.Element, xyz: Iterable[float], R: np.ndarray | None = None) -> None:
    o = elem.find("origin")
    if o is None:
        o = ET.Element("origin")
        elem.insert(0, o)
    o.set("xyz", _fmt(xyz))
    o.set("rpy", _fmt(matrix_to_rpy(R) if R is not None else (0.0, 0.0, 0.0)))


def load_stl_vertices(path: Path) -> np.ndarray:
    """Vertices (N x 3) of a binary or ASCII STL file."""
    data = path.read_bytes()
    if data[:5] == b"solid" and b"facet" in data[:512]:
        rows = [line.split()[1:4] for line in data.decode(errors="replace").splitlines() if "vertex" in line]
        return np.array(rows, dtype=float)
    n = int(np.frombuffer(data, np.uint32, 1, 80)[0])
    rec = np.dtype([("n", "<f4", 3), ("v", "<f4", (3, 3)), ("a", "<u2")])
    return np.frombuffer(data, rec, n, 84)["v"].reshape(-1, 3).astype(float)


def _read_inertia(inertial: ET.Element) -> tuple[float, np.ndarray, np.ndarray]:
    """``(mass, com, inertia)`` of an ``<inertial>``; inertia (3x3) about the com, link axes."""
    mass_el = inertial.find("mass")
    mass = float(mass_el.get("value", 0.0)) if mass_el is not None else 0.0
    com, R = read_origin(inertial)
    a = inertial.find("inertia")
    g = (lambda k: float(a.get(k, 0.0))) if a is not None else (lambda k: 0.0)
    I_local = np.array(
        [
            [g("ixx"), g("ixy"), g("ixz")],
            [g("ixy"), g("iyy"), g("iyz")],
            [g("ixz"), g("iyz"), g("izz")],
        ]
    )
    return mass, com, R @ I_local @ R.T


def _write_inertia(inertial: ET.Element, mass: float, com: np.ndarray, inertia: np.ndarray) -> None:
    for child in list(inertial):
        inertial.remove(child)
    ET.SubElement(inertial, "origin", xyz=_fmt(com), rpy="0 0 0")
    ET.SubElement(inertial, "mass", value=repr(float(mass)))
    keys = {"ixx": (0, 0), "ixy": (0, 1), "ixz": (0, 2), "iyy": (1, 1), "iyz": (1, 2), "izz": (2, 2)}
    ET.SubElement(inertial, "inertia", {k: repr(float(inertia[i, j])) for k, (i, j) in keys.items()})


def inertia_is_valid(inertia: np.ndarray) -> bool:
    """Positive definite and satisfying the triangle inequality ``Iₐ + I_b ≥ I_c``."""
    e = np.linalg.eigvalsh(0.5 * (inertia + inertia.T))
    return bool(e[0] > 0.0 and e[0] + e[1] >= e[2] * (1.0 - 1e-9))


def equivalent_box(mass: float, inertia: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Solid box with mass ``mass`` and inertia ``inertia``: ``(size xyz, R principal axes)``."""
    e, V = np.linalg.eigh(0.5 * (inertia + inertia.T))
    if np.linalg.det(V) < 0:
        V[:, 2] = -V[:, 2]
    s = 6.0 / max(mass, 1e-9)
    sq = np.array([e[1] + e[2] - e[0], e[0] + e[2] - e[1], e[0] + e[1] - e[2]]) * s
    return np.sqrt(np.clip(sq, 1e-6, None)), V


# --------------------------------------------------------------------------- the tree
