"""The robots lta-console knows: ``names()``, ``get(name)``, ``summaries()``.

Adding a robot: write ``robots/<name>.py`` with a :class:`~robots.recipe.RobotRecipe`
named ``RECIPE`` and list the module in :data:`_RECIPES`.
"""

from __future__ import annotations

import functools
import importlib

from robots.description import RobotDescription
from robots.errors import UnknownRobotError
from robots.recipe import RobotRecipe, build

DEFAULT = "b1_z1"
#: registry key -> module defining RECIPE (imported lazily).
_RECIPES: dict[str, str] = {
    "b1_z1": "robots.b1_z1",
    "go2_z1": "robots.go2_z1",
    "anymal_kinova": "robots.anymal_kinova",
}


def names() -> list[str]:
    """Registered robot names, the default (``b1_z1``) first."""
    return list(_RECIPES)


def recipe(name: str) -> RobotRecipe:
    if name not in _RECIPES:
        raise UnknownRobotError(f"unknown robot {name!r}; valid names: {names()}")
    return importlib.import_module(_RECIPES[name]).RECIPE


def get(name: str = DEFAULT) -> RobotDescription:
    """The processed description of robot ``name`` (built once, then cached).

    Raises :class:`~robots.errors.UnknownRobotError` (a ``KeyError``) listing the valid names.
    """
    return _build_cached(name)


@functools.cache
def _build_cached(name: str) -> RobotDescription:
    return build(recipe(name))


def summaries() -> list[str]:
    """One line per robot for ``lta-console robots``: ``name  summary`` (default marked)."""
    width = max(len(n) for n in names())
    return [f"{n:<{width}}  {recipe(n).summary}{'  (default)' if n == DEFAULT else ''}" for n in names()]
