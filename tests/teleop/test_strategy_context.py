"""The strategies' view of the controller (``StrategyContext``) is the whole contract:
the controller provides every member, and the strategies use no other."""

from __future__ import annotations

import ast
import inspect
from pathlib import Path

from lta_control.teleop import crawl_problem, lta_m_walk, single_foot, strategies, strategy_base
from lta_control.teleop.controller import TeleopController
from lta_control.teleop.strategy_context import StrategyContext
from robots import registry


def _members() -> set[str]:
    names = set(StrategyContext.__annotations__)
    names |= {
        n
        for n, v in vars(StrategyContext).items()
        if (inspect.isfunction(v) or isinstance(v, property)) and not n.startswith("_")
    }
    return names


def test_the_teleop_controller_provides_every_member_of_the_context():
    ctl = TeleopController(registry.get("b1_z1"))
    missing = sorted(n for n in _members() if not hasattr(ctl, n))
    assert missing == []


def test_strategies_touch_the_controller_only_through_the_context():
    """Every attribute read or written on a controller-typed name in the strategy modules (``ctl``,
    ``c``, ``self.ctl``) is a member of StrategyContext."""
    used: set[str] = set()
    written: set[str] = set()
    nodes = [
        n
        for m in (strategies, single_foot, strategy_base, crawl_problem, lta_m_walk)
        for n in ast.walk(ast.parse(Path(m.__file__).read_text()))
    ]
    for node in nodes:
        if not isinstance(node, ast.Attribute):
            continue
        v = node.value
        if (isinstance(v, ast.Name) and v.id in ("ctl", "c")) or (
            isinstance(v, ast.Attribute) and v.attr == "ctl" and isinstance(v.value, ast.Name)
        ):
            used.add(node.attr)
            if not isinstance(node.ctx, ast.Load):
                written.add(node.attr)
    assert used, "found no controller accesses: the check would pass vacuously"
    assert sorted(used - _members()) == []
    # Strategies change the controller only through what they return (Problem, StrategyUpdate).
    assert sorted(written) == []


def test_the_ast_check_sees_a_write_through_the_context():
    """The write check above is not vacuous: an assignment through ``c`` has a Store context."""
    node = ast.parse("c.q = 1").body[0]
    assert isinstance(node, ast.Assign)
    target = node.targets[0]
    assert isinstance(target, ast.Attribute) and isinstance(target.ctx, ast.Store)
