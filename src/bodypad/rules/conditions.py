"""Evaluating a validated condition tree tick by tick, with the hysteresis state of each threshold.

A number threshold latches: ``above: 10, hysteresis: 3`` turns true when the value goes above 10
and stays true until it falls to 7 or below; ``below`` mirrors it; both together describe a band
that widens by the hysteresis on each side once true. Every leaf is evaluated every tick (no
short-circuit), so a latch inside ``and``/``or``/``not`` always follows its feature.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from bodypad.rules.model import AllOf, AnyOf, Condition, FeatureTest, Not


class _Leaf:
    __slots__ = ("test", "latched")

    def __init__(self, test: FeatureTest) -> None:
        self.test = test
        self.latched = False

    def evaluate(self, values: Mapping[str, Any]) -> bool:
        test = self.test
        value = values[test.feature]
        if test.kind != "number":
            return bool(value)
        margin = test.hysteresis if self.latched else 0.0
        on = True
        if test.above is not None:
            on = value > test.above - margin
        if test.below is not None:
            on = on and value < test.below + margin
        self.latched = on
        return on


class CompiledCondition:
    """A condition ready to run: ``evaluate(values) -> bool``; `reset()` clears every latch.

    `values` maps each feature name the condition reads to its value (already read by kind:
    float, bool, or an event count).
    """

    def __init__(self, condition: Condition) -> None:
        self.condition = condition
        self._leaves: list[_Leaf] = []
        self._root = self._build(condition)

    def _build(self, c: Condition) -> Any:
        if isinstance(c, FeatureTest):
            leaf = _Leaf(c)
            self._leaves.append(leaf)
            return leaf
        if isinstance(c, Not):
            return ("not", self._build(c.item))
        return ("and" if isinstance(c, AllOf) else "or", [self._build(item) for item in c.items])

    def evaluate(self, values: Mapping[str, Any]) -> bool:
        return self._eval(self._root, values)

    def _eval(self, node: Any, values: Mapping[str, Any]) -> bool:
        if isinstance(node, _Leaf):
            return node.evaluate(values)
        op, arg = node
        if op == "not":
            return not self._eval(arg, values)
        results = [self._eval(child, values) for child in arg]
        return all(results) if op == "and" else any(results)

    def reset(self) -> None:
        for leaf in self._leaves:
            leaf.latched = False

    def latches(self) -> dict[str, bool]:
        """Latched (true) state of each number threshold, by feature name (the last leaf wins on repeats)."""
        return {leaf.test.feature: leaf.latched for leaf in self._leaves if leaf.test.kind == "number"}


__all__ = ["AllOf", "AnyOf", "CompiledCondition", "Condition", "FeatureTest", "Not"]
