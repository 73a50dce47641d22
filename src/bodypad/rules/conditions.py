"""Evaluating a validated condition tree tick by tick, with the hysteresis state of each threshold.

A number threshold latches: ``above: 10, hysteresis: 3`` turns true when the value goes above 10
and stays true until it falls to 7 or below; ``below`` mirrors it; both together describe a band
that widens by the hysteresis on each side once true. Every leaf is evaluated every tick (no
short-circuit), so a latch inside ``and``/``or``/``not`` always follows its feature.

Features are read by slot: a condition is compiled with each feature's slot in the run's frame
layout (`bodypad.core.feature_frame`) and evaluated on the frame's values.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from typing import Any

from bodypad.rules.model import AllOf, AnyOf, Condition, FeatureTest, Not

#: A frame's values, by slot (`bodypad.core.feature_frame.FeatureFrame.slot_values`).
Values = Sequence[Any]


class _Leaf:
    __slots__ = ("latched", "slot", "test")

    def __init__(self, test: FeatureTest, slot: int) -> None:
        self.test = test
        self.slot = slot
        self.latched = False

    def evaluate(self, values: Values) -> bool:
        test = self.test
        value = values[self.slot]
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


def _both(first: Callable[[Values], bool], second: Callable[[Values], bool]) -> Callable[[Values], bool]:
    return lambda values: first(values) & second(values)


def _either(first: Callable[[Values], bool], second: Callable[[Values], bool]) -> Callable[[Values], bool]:
    return lambda values: first(values) | second(values)


class CompiledCondition:
    """A condition ready to run: ``evaluate(values) -> bool``; `reset()` clears every latch.

    `slots` gives each feature name the condition reads its slot in `values`, a frame's values (float
    for a number, bool, or an event count; usable: the caller checked).
    """

    def __init__(self, condition: Condition, slots: Mapping[str, int]) -> None:
        self.condition = condition
        self._slots = slots
        self._leaves: list[_Leaf] = []
        #: ``evaluate(values) -> bool``: the whole tree as one function.
        self.evaluate: Callable[[Values], bool] = self._build(condition)

    def _build(self, c: Condition) -> Callable[[Values], bool]:
        """The tree as nested functions, built once (walking the tree each tick costs more)."""
        if isinstance(c, FeatureTest):
            slot = self._slots[c.feature]
            leaf = _Leaf(c, slot)
            self._leaves.append(leaf)
            if c.kind != "number":  # no latch: true when the value is
                return lambda values: bool(values[slot])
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
