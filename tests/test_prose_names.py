"""Names in prose resolve: every project name a docstring, the README or ``docs/`` mentions exists.

Two kinds of mention are checked, wherever they stand in the text:

- a dotted name rooted in a product package (``app.serve.service.ControlService``,
  ``lta_control.teleop.hand_code``): the longest importable module prefix is imported and
  the rest looked up as attributes (a dataclass field or method counts);
- a repository path to a file (Python, Markdown, a picture, a clip, weights, ...) or a
  folder (``app/loop/heap.py``, ``docs/wire.md``, ``lta_control/wbc/tasks/``): it must
  exist in the repository (``../shared/...`` paths are the shared folder's, checked only
  where it is present).

Docstrings are read with ``ast`` (module, class and function docstrings of the product
packages, ``bench/``, ``scripts/`` and ``tests/``). Each check is shown to fire on text that
names something missing.
"""

from __future__ import annotations

import ast
import importlib
import re
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
PACKAGES = ("app", "lta_control", "mocap_adapters", "operator_ui", "robots")
DOC_ROOTS = (*PACKAGES, "bench", "scripts", "tests")

_DOTTED = re.compile(r"(?<![\w./-])((?:" + "|".join(PACKAGES) + r")(?:\.[A-Za-z_]\w*)+)")
_ROOTS = "|".join((*DOC_ROOTS, "docs", "recordings"))
_EXT = "py|md|png|json5|bvh|csv|toml|npz|json|urdf|sh"
_PATH = re.compile(rf"(?<![\w./-])((?:\.\./shared/|(?:{_ROOTS})/)[\w./-]*?(?:\.(?:{_EXT})|/))(?![\w/])")


def docstrings(path: Path) -> list[tuple[int, str]]:
    """(line, text) of every module, class and function docstring in a Python file."""
    tree = ast.parse(path.read_text(), str(path))
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Module | ast.ClassDef | ast.FunctionDef | ast.AsyncFunctionDef):
            doc = ast.get_docstring(node, clean=False)
            if doc:
                line = node.body[0].lineno if node.body else 1
                out.append((line, doc))
    return out


def prose() -> list[tuple[str, str]]:
    """(where, text) for every docstring, the READMEs and each page under ``docs/``."""
    pages = [REPO / "README.md", REPO / "tests" / "README.md", *sorted((REPO / "docs").rglob("*.md"))]
    out = [(str(p.relative_to(REPO)), p.read_text()) for p in pages]
    for root in DOC_ROOTS:
        for f in sorted((REPO / root).rglob("*.py")):
            out += [(f"{f.relative_to(REPO)}:{line}", doc) for line, doc in docstrings(f)]
    return out


def resolves(dotted: str) -> bool:
    """Whether ``dotted`` names a module, or an attribute path below one."""
    parts = dotted.rstrip(".").split(".")
    for i in range(len(parts), 0, -1):
        try:
            obj = importlib.import_module(".".join(parts[:i]))
        except ImportError:
            continue
        for attr in parts[i:]:
            fields = getattr(obj, "__dataclass_fields__", {})
            if attr in fields:
                obj = fields[attr]
                continue
            if not hasattr(obj, attr):
                return False
            obj = getattr(obj, attr)
        return True
    return False


def path_exists(rel: str) -> bool | None:
    """Whether a mentioned path exists; None for a ``../shared`` path with no shared folder here."""
    p = (REPO / rel).resolve()
    if rel.startswith("../shared/") and not (REPO.parent / "shared").is_dir():
        return None
    return p.exists()


def unresolved(items: list[tuple[str, str]]) -> list[str]:
    bad = []
    for where, text in items:
        for m in _DOTTED.finditer(text):
            name = m.group(1).rstrip(".")
            if not resolves(name):
                bad.append(f"{where}: {name}")
        for m in _PATH.finditer(text):
            if path_exists(m.group(1)) is False:
                bad.append(f"{where}: {m.group(1)}")
    return sorted(set(bad))


def test_every_name_and_path_in_docstrings_readme_and_docs_resolves():
    items = prose()
    assert len(items) > 500  # the walk saw the docstrings
    assert unresolved(items) == []


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        (
            "opens with ``lta_control.teleop.operator_frame.OperatorFrame``",
            "lta_control.teleop.operator_frame",
        ),
        ("see :class:`app.serve.service.NoSuchService`", "app.serve.service.NoSuchService"),
        ("the loop (`app/loop/no_such_file.py`)", "app/loop/no_such_file.py"),
        ("tasks live in lta_control/wbc/no_such_folder/ today", "lta_control/wbc/no_such_folder/"),
    ],
)
def test_a_missing_name_or_path_is_reported(text, expected):
    found = unresolved([("x.md", text)])
    assert found and found[0].startswith(f"x.md: {expected}"), found


def test_names_that_exist_are_not_reported():
    text = (
        "``app.serve.service.ControlService``, ``lta_control.teleop.config.TeleopConfig.ts4_gait``, "
        "`app/loop/heap.py`, `lta_control/wbc/tasks/` and a sentence ending in app.cli."
    )
    assert unresolved([("x.md", text)]) == []
