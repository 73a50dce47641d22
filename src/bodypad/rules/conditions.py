"""Evaluating a validated condition tree tick by tick, with the hysteresis state of each threshold.

A number threshold latches: ``above: 10, hysteresis: 3`` turns true when the value goes above 10
and stays true until it falls to 7 or below; ``below`` mirrors it; both together describe a band
that widens by the hysteresis on each side once true. Every leaf is evaluated every tick (no
short-circuit), so a latch inside ``and``/``or``/``not`` always follows its feature.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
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


def _both(first: Callable[[Mapping[str, Any]], bool],
          second: Callable[[Mapping[str, Any]], bool]) -> Callable[[Mapping[str, Any]], bool]:
    return lambda values: first(values) & second(values)


def _either(first: Callable[[Mapping[str, Any]], bool],
            second: Callable[[Mapping[str, Any]], bool]) -> Callable[[Mapping[str, Any]], bool]:
    return lambda values: first(values) | second(values)


class CompiledCondition:
    """A condition ready to run: ``evaluate(values) -> bool``; `reset()` clears every latch.

    `values` maps each feature name the condition reads to its value (already read by kind:
    float, bool, or an event count).
    """

    def __init__(self, condition: Condition) -> None:
        self.condition = condition
        self._leaves: list[_Leaf] = []
        #: ``evaluate(values) -> bool``: the whole tree as one function.
        self.evaluate: Callable[[Mapping[str, Any]], bool] = self._build(condition)

    def _build(self, c: Condition) -> Callable[[Mapping[str, Any]], bool]:
        """The tree as nested functions, built once (walking the tree each tick costs more)."""
        if isinstance(c, FeatureTest):
            leaf = _Leaf(c)
            self._leaves.append(leaf)
            if c.kind != "number":  # no latch: true when the value is
                feature = c.feature
                return lambda values: bool(values[feature])
            return leaf.evaluate
        if isinstance(c, Not):
            item = self._build(c.item)
            return lambda values: not item(values)
        items = [self._build(item) for item in c.items]
        if not items:
            return (lambda values: True) if isinstance(c, AllOf) else (lambda values: False)
        # Folded pairwise with & and | on the items' bools: unlike `and`/`or`, both sides always run (no
        # short-circuit), so every latch follows its feature; cheaper per tick than all()/any() of a list.
        node = items[0]
        for item in items[1:]:
            node = _both(node, item) if isinstance(c, AllOf) else _either(node, item)
        return node

    def reset(self) -> None:
        for leaf in self._leaves:
            leaf.latched = False

    def latches(self) -> dict[str, bool]:
        """Latched (true) state of each number threshold, by feature name (the last leaf wins on repeats)."""
        return {leaf.test.feature: leaf.latched for leaf in self._leaves if leaf.test.kind == "number"}


__all__ = ["AllOf", "AnyOf", "CompiledCondition", "Condition", "FeatureTest", "Not"]
