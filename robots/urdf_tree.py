"""A URDF document as a tree: parsing, writing and read-only queries.

:class:`UrdfTree` is the base of :class:`~robots.urdf_tools.Urdf`, which adds the
repairs and composition; everything here leaves the tree unchanged. Lengths in metres,
angles in radians, masses in kg.
"""

from __future__ import annotations

import copy
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path
from typing import Self

import numpy as np

from robots.errors import RobotDataError
from robots.urdf_geometry import _read_inertia, read_origin

_MOVING_TYPES = ("revolute", "continuous")


@dataclass(frozen=True)
class UrdfJoint:
    """An actuated URDF joint as read from ``<limit>``."""

    name: str
    lower: float
    upper: float
    velocity: float
    effort: float


class UrdfTree:
    """A URDF ``xml.etree`` tree and its read-only queries (links, joints, poses, limits)."""

    def __init__(self, root: ET.Element, source: str = "<string>") -> None:
        if root.tag != "robot":
            raise RobotDataError(f"{source}: root element is <{root.tag}>, expected <robot>")
        self.root = root
        self.source = source
        self.log: list[str] = []

    @classmethod
    def from_file(cls, path: Path) -> Self:
        return cls(ET.parse(path).getroot(), str(path))

    def to_xml(self) -> str:
        tree = copy.deepcopy(self.root)
        ET.indent(tree, space="  ")
        return '<?xml version="1.0"?>\n' + ET.tostring(tree, encoding="unicode") + "\n"

    # ---------------------------------------------------------------- queries

    def links(self) -> dict[str, ET.Element]:
        return {e.get("name", ""): e for e in self.root.findall("link")}

    def joints(self) -> dict[str, ET.Element]:
        return {e.get("name", ""): e for e in self.root.findall("joint")}

    def link(self, name: str) -> ET.Element:
        links = self.links()
        if name not in links:
            raise RobotDataError(f"{self.source}: no link {name!r}; links: {sorted(links)}")
        return links[name]

    def parent_joint(self, link: str) -> ET.Element | None:
        for j in self.root.findall("joint"):
            if j.find("child").get("link") == link:
                return j
        return None

    def child_joints(self, link: str) -> list[ET.Element]:
        return [j for j in self.root.findall("joint") if j.find("parent").get("link") == link]

    def root_link(self) -> str:
        children = {j.find("child").get("link") for j in self.root.findall("joint")}
        roots = [n for n in self.links() if n not in children]
        if len(roots) != 1:
            raise RobotDataError(f"{self.source}: expected one root link, found {roots}")
        return roots[0]

    def mass(self, link: str) -> float:
        inertial = self.link(link).find("inertial")
        return _read_inertia(inertial)[0] if inertial is not None else 0.0

    def fixed_pose(self, link: str, ancestor: str) -> tuple[np.ndarray, np.ndarray]:
        """``(p, R)`` of ``link`` in ``ancestor`` through fixed joints only."""
        p, R = np.zeros(3), np.eye(3)
        name = link
        while name != ancestor:
            j = self.parent_joint(name)
            if j is None or j.get("type") != "fixed":
                raise RobotDataError(f"{self.source}: {link!r} is not rigidly attached to {ancestor!r}")
            jp, jR = read_origin(j)
            p, R = jp + jR @ p, jR @ R
            name = j.find("parent").get("link")
        return p, R

    def actuated_joints(self) -> list[UrdfJoint]:
        """Non-fixed joints in file order with their ``<limit>`` values."""
        out = []
        for j in self.root.findall("joint"):
            if j.get("type") == "fixed":
                continue
            if j.get("type") not in _MOVING_TYPES:
                raise RobotDataError(
                    f"{self.source}: joint {j.get('name')!r} type {j.get('type')!r} unsupported"
                )
            lim = j.find("limit")
            if lim is None or lim.get("effort") is None or lim.get("velocity") is None:
                raise RobotDataError(f"{self.source}: joint {j.get('name')!r} lacks effort/velocity limits")
            out.append(
                UrdfJoint(
                    j.get("name", ""),
                    float(lim.get("lower", "nan")),
                    float(lim.get("upper", "nan")),
                    float(lim.get("velocity")),
                    float(lim.get("effort")),
                )
            )
        return out
