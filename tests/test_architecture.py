"""The import graph keeps the layers apart (``docs/architecture.md``).

Walks every module of the product packages with ``ast`` (imports anywhere in a module
count, including function-level and ``TYPE_CHECKING`` ones) and fails on:

- ``lta_control`` (the control stack, no I/O) importing ``app``, ``operator_ui``,
  ``mocap_adapters``, a simulator, a UI or a network library;
- ``mocap_adapters`` importing ``lta_control.teleop`` (sources yield frames; what a
  gesture means is the teleop's business);
- ``mujoco`` imported anywhere but ``app/backends/`` and ``robots/`` (model generation);
- any import cycle between modules;
- ``app`` packages importing upwards in :data:`APP_ORDER` (the CLI's verbs on top, the
  use cases below them, the loop, sinks and backends at the bottom), a module loose at
  ``app/``'s root, or an ``app`` package that :data:`APP_ORDER` does not place;
- a product module over :data:`MAX_LINES` lines.

The rules are checked on the real tree, and each is shown to fire on a small tree
that breaks it.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
PACKAGES = ("app", "lta_control", "mocap_adapters", "operator_ui", "robots")

#: (importing package prefix, forbidden import prefixes)
_NO_IO = ("app", "operator_ui", "mocap_adapters", "mujoco", "viser", "socket", "zenoh", "rerun", "http")
FORBIDDEN: tuple[tuple[str, tuple[str, ...]], ...] = (
    ("lta_control", (*_NO_IO, "urllib", "selenium")),
    ("mocap_adapters", ("lta_control.teleop",)),
    ("operator_ui", ("mujoco",)),
)
#: Where ``mujoco`` may be imported.
MUJOCO_ALLOWED = ("app.backends", "robots")

#: ``app``'s packages, top to bottom: a module may import its own package and those below
#: it, never one above. The verbs (``cli``, ``commands``), then the use cases (``serve``
#: records datasets and walks TS4 with π_LM; ``replay`` and ``walk`` use the operator's
#: calibration and π_LM; ``learning`` runs the LTA-M stack), then what every use case
#: shares: the loop, its sinks and the backends.
APP_ORDER = (
    "app.cli",
    "app.commands",
    "app.serve",
    "app.dataset",
    "app.replay",
    "app.walk",
    "app.robot",
    "app.learning",
    "app.operator",
    "app.sinks",
    "app.loop",
    "app.backends",
)
#: The only modules at ``app/``'s root.
APP_ROOT = ("app", "app.cli")
#: One concept per module, about 400 lines at most (the style guide); a little slack.
MAX_LINES = 420


def module_imports(root: Path, packages: tuple[str, ...] = PACKAGES) -> dict[str, set[str]]:
    """Module name -> every absolute module name it imports (``from a import b`` gives
    ``a`` and ``a.b``; relative imports resolved against the package)."""
    out: dict[str, set[str]] = {}
    for pkg in packages:
        for f in sorted((root / pkg).rglob("*.py")):
            parts = f.relative_to(root).with_suffix("").parts
            is_init = parts[-1] == "__init__"
            name = ".".join(parts[:-1] if is_init else parts)
            here = name.split(".") if is_init else name.split(".")[:-1]
            deps: set[str] = set()
            for node in ast.walk(ast.parse(f.read_text(), str(f))):
                if isinstance(node, ast.Import):
                    deps.update(a.name for a in node.names)
                elif isinstance(node, ast.ImportFrom):
                    base = here[: len(here) - node.level + 1] if node.level else []
                    mod = ".".join([*base, *([node.module] if node.module else [])])
                    deps.add(mod)
                    deps.update(f"{mod}.{a.name}" for a in node.names)
            out[name] = deps
    return out


def _under(name: str, prefix: str) -> bool:
    return name == prefix or name.startswith(prefix + ".")


def layer_violations(graph: dict[str, set[str]]) -> list[str]:
    bad = []
    for mod, deps in graph.items():
        for owner, banned in FORBIDDEN:
            if _under(mod, owner):
                bad += [f"{mod} imports {d}" for d in sorted(deps) if any(_under(d, b) for b in banned)]
        if not any(_under(mod, a) for a in MUJOCO_ALLOWED) and any(_under(d, "mujoco") for d in deps):
            bad.append(f"{mod} imports mujoco (only {', '.join(MUJOCO_ALLOWED)} may)")
    return sorted(set(bad))


def _app_package(name: str) -> str | None:
    return next((p for p in APP_ORDER if _under(name, p)), None)


def app_order_violations(graph: dict[str, set[str]]) -> list[str]:
    """Imports that go up :data:`APP_ORDER`, modules at ``app/``'s root, unplaced packages."""
    bad = []
    for mod, deps in graph.items():
        if not _under(mod, "app") or mod in APP_ROOT:
            continue
        here = _app_package(mod)
        if here is None:
            bad.append(f"{mod} is in no package of APP_ORDER (app/'s root holds only cli.py)")
            continue
        for d in sorted(deps):
            there = _app_package(d)
            if there is not None and APP_ORDER.index(there) < APP_ORDER.index(here):
                bad.append(f"{mod} imports {d} ({here} is below {there})")
    return sorted(set(bad))


def import_cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """Strongly connected components of more than one module (Tarjan, iterative)."""
    edges = {m: sorted(d for d in deps if d in graph and d != m) for m, deps in graph.items()}
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    cycles: list[list[str]] = []
    counter = 0
    for root in edges:
        if root in index:
            continue
        work = [(root, iter(edges[root]))]
        index[root] = low[root] = counter
        counter += 1
        stack.append(root)
        on_stack.add(root)
        while work:
            v, it = work[-1]
            w = next(it, None)
            if w is not None:
                if w not in index:
                    index[w] = low[w] = counter
                    counter += 1
                    stack.append(w)
                    on_stack.add(w)
                    work.append((w, iter(edges[w])))
                elif w in on_stack:
                    low[v] = min(low[v], index[w])
                continue
            work.pop()
            if work:
                low[work[-1][0]] = min(low[work[-1][0]], low[v])
            if low[v] == index[v]:
                comp = []
                while True:
                    x = stack.pop()
                    on_stack.discard(x)
                    comp.append(x)
                    if x == v:
                        break
                if len(comp) > 1:
                    cycles.append(sorted(comp))
    return cycles


def test_the_layers_import_only_downwards():
    assert layer_violations(module_imports(REPO)) == []


def test_app_packages_import_only_down_their_order():
    assert app_order_violations(module_imports(REPO)) == []


def test_app_root_holds_only_the_cli():
    assert sorted(p.name for p in (REPO / "app").iterdir() if p.suffix == ".py") == ["__init__.py", "cli.py"]
    for pkg in (p for p in (REPO / "app").iterdir() if p.is_dir() and p.name != "__pycache__"):
        doc = ast.get_docstring(ast.parse((pkg / "__init__.py").read_text()))
        assert doc, f"app/{pkg.name}/__init__.py has no docstring saying what the package is"


def test_no_module_is_over_the_size_limit():
    roots = (*PACKAGES, "tests", "bench", "scripts", "recordings")
    long = {
        str(f.relative_to(REPO)): n
        for r in roots
        for f in (REPO / r).rglob("*.py")
        if (n := len(f.read_text().splitlines())) > MAX_LINES
    }
    assert long == {}


def test_no_module_takes_part_in_an_import_cycle():
    assert import_cycles(module_imports(REPO)) == []


def _tree(tmp_path: Path, files: dict[str, str]) -> dict[str, set[str]]:
    for rel, text in files.items():
        p = tmp_path / rel
        p.parent.mkdir(parents=True, exist_ok=True)
        p.write_text(text)
    return module_imports(tmp_path, ("app", "lta_control", "mocap_adapters", "operator_ui"))


@pytest.mark.parametrize(
    ("files", "expected"),
    [
        ({"lta_control/wbc/x.py": "import mujoco\n"}, "lta_control.wbc.x imports mujoco"),
        ({"lta_control/x.py": "from app.serve.service import ControlService\n"},
         "lta_control.x imports app.serve.service"),
        ({"lta_control/x.py": "def f():\n    import socket\n"}, "lta_control.x imports socket"),
        ({"mocap_adapters/s.py": "from lta_control.teleop.hand_code import code\n"},
         "mocap_adapters.s imports lta_control.teleop"),
        ({"operator_ui/c.py": "import mujoco\n"}, "operator_ui.c imports mujoco"),
        ({"app/walk/run.py": "import mujoco\n"}, "app.walk.run imports mujoco (only"),
    ],
)  # fmt: skip
def test_each_layer_rule_fires_on_a_tree_that_breaks_it(tmp_path, files, expected):
    found = layer_violations(_tree(tmp_path, files))
    assert any(v.startswith(expected) for v in found), found


@pytest.mark.parametrize(
    ("files", "expected"),
    [
        ({"app/loop/x.py": "from app.serve.service import ControlService\n"},
         "app.loop.x imports app.serve.service (app.loop is below app.serve)"),
        ({"app/learning/x.py": "def f():\n    from app.commands import common\n"},
         "app.learning.x imports app.commands"),
        ({"app/loose.py": ""}, "app.loose is in no package"),
        ({"app/newpkg/x.py": ""}, "app.newpkg.x is in no package"),
    ],
)  # fmt: skip
def test_each_app_order_rule_fires_on_a_tree_that_breaks_it(tmp_path, files, expected):
    found = app_order_violations(_tree(tmp_path, files))
    assert any(v.startswith(expected) for v in found), found


def test_a_cycle_is_found_even_through_a_type_checking_import(tmp_path):
    graph = _tree(
        tmp_path,
        {
            "lta_control/__init__.py": "",
            "lta_control/a.py": "from lta_control.b import B\n",
            "lta_control/b.py": (
                "from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n    from lta_control import a\n"
            ),
            "lta_control/c.py": "from . import a\n",
        },
    )
    assert import_cycles(graph) == [["lta_control.a", "lta_control.b"]]


def test_every_error_the_packages_define_derives_from_lta_error():
    import importlib
    import inspect

    from lta_control.errors import LtaError

    found, bad = [], []
    for mod in module_imports(REPO):
        m = importlib.import_module(mod)
        for name, obj in vars(m).items():
            if inspect.isclass(obj) and issubclass(obj, Exception) and obj.__module__ == mod:
                found.append(name)
                if not issubclass(obj, LtaError):
                    bad.append(f"{mod}.{name}")
    assert len(found) >= 10, found  # the walk saw the packages' errors
    assert bad == []
