"""What rules read: feature names, `when` conditions and the `analog` input of an analog rule.

A condition is exactly one of ``feature`` (with thresholds for a number feature), ``and``, ``or``
or ``not``; which thresholds make sense depends on the feature's kind, so these are checked here by
hand, and the thresholds' plain checks come from `bodypad.rules.schema.CONDITION`. An analog
input's curve keys are checked from `bodypad.rules.schema.ANALOG_INPUT`; its clamp depends on
where the value goes (the `do` of the rule).
"""

from __future__ import annotations

import math
from typing import Any

from bodypad.core.curves import AnalogCurve
from bodypad.core.feature_catalog import (
    BOOL,
    EVENT,
    FEATURES,
    GESTURE_DISTANCE_SUFFIX,
    GESTURE_PREFIX,
    NUMBER,
    FeatureSpec,
)
from bodypad.files.yaml import PathParts
from bodypad.rules import schema
from bodypad.rules.checks import Number, nearest
from bodypad.rules.model import AllOf, AnyOf, Condition, FeatureTest, Not
from bodypad.rules.validate.actions import Target
from bodypad.rules.validate.values import Invalid, Report, did_you_mean, found, number_text

_THRESHOLDS = ("above", "below", "hysteresis")


class Features:
    """The features a profile may read: the catalogue, and the two features of each declared learned gesture."""

    def __init__(self) -> None:
        self.gesture_files: dict[str, str] = {}
        self.gesture_specs: dict[str, FeatureSpec] = {}

    def declare_gesture(self, name: str, file: str) -> None:
        """``gesture.NAME`` (an event) and ``gesture.NAME_distance`` (a number) become readable."""
        event, distance = f"{GESTURE_PREFIX}{name}", f"{GESTURE_PREFIX}{name}{GESTURE_DISTANCE_SUFFIX}"
        self.gesture_files[name] = file
        self.gesture_specs[event] = FeatureSpec(event, EVENT, "", f"the learned gesture {name} was recognised")
        self.gesture_specs[distance] = FeatureSpec(
            distance, NUMBER, "", f"distance of the last window to the nearest {name} example, in units of its "
            "rejection threshold (below 1: recognised)", (0.0, math.inf))

    def spec(self, report: Report, value: Any, path: PathParts) -> FeatureSpec:
        """The feature named by `value`; reported with the nearest name (or how to declare a gesture) otherwise."""
        if isinstance(value, str) and value in FEATURES:
            return FEATURES[value]
        if isinstance(value, str) and value in self.gesture_specs:
            return self.gesture_specs[value]
        hint = feature_hint(value) if isinstance(value, str) else ""
        if isinstance(value, str) and value.startswith(GESTURE_PREFIX):
            gesture = value.removeprefix(GESTURE_PREFIX).removesuffix(GESTURE_DISTANCE_SUFFIX)
            if gesture in self.gesture_files:
                hint = did_you_mean(value, self.gesture_specs)
            else:
                best = nearest(gesture, self.gesture_files)
                hint = (f" (did you mean the declared {GESTURE_PREFIX}{best}? or " if best else " (") + (
                    f"declare the learned gesture at the top: gestures: {{{gesture}: FILE.npz}})")
        raise report.fail(path, f"expected a feature name (`bodypad features` lists them), found {found(value)}{hint}")


def feature_hint(name: str) -> str:
    """Nearest feature names: by the whole name, else by the part after the dot (``walking``)."""
    best = nearest(name, FEATURES)
    if best is not None:
        return f" (did you mean {best!r}?)"
    group, _, leaf = name.rpartition(".")
    by_leaf: dict[str, list[str]] = {}
    for full in FEATURES:
        by_leaf.setdefault(full.partition(".")[2], []).append(full)
    prefixed = [full for full in FEATURES if len(leaf) >= 4 and full.partition(".")[2].startswith(leaf)]
    leaf_best = nearest(leaf, by_leaf)
    if not prefixed and leaf_best is None:
        return ""
    candidates = prefixed or by_leaf[str(leaf_best)]
    same_group = [c for c in candidates if group and c.startswith(f"{group}.")]
    if same_group or len(candidates) == 1:
        return f" (did you mean {(same_group or candidates)[0]!r}?)"
    return f" (did you mean {' or '.join(repr(c) for c in candidates[:2])}?)"


def condition(report: Report, features: Features, value: Any, path: PathParts, *, negated: bool = False) -> Condition:
    """A `when` condition; `negated` is true under an odd number of ``not`` (where events make no sense)."""
    cond = report.mapping(value, path, "a condition (a mapping with feature, and, or or not)")
    kinds = [k for k in schema.CONDITION_KINDS if k in cond]
    if len(kinds) != 1:
        what = "none" if not kinds else " and ".join(repr(k) for k in kinds)
        report.check_keys(cond, path, schema.CONDITION)
        raise report.fail(path, f"expected exactly one of 'feature', 'and', 'or' or 'not', found {what}")
    kind = kinds[0]
    if kind in ("and", "or"):
        report.check_keys(cond, path, (kind,), {k: f"thresholds belong in each condition inside '{kind}'"
                                                for k in _THRESHOLDS})
        items = cond[kind]
        if not isinstance(items, list) or not items:
            raise report.fail((*path, kind), f"expected a list of conditions, found {found(items)}")
        built: list[Condition] = []
        failed = False
        for index, item in enumerate(items):
            try:
                built.append(condition(report, features, item, (*path, kind, index), negated=negated))
            except Invalid:
                failed = True
        if failed:
            raise Invalid()
        return AllOf(tuple(built)) if kind == "and" else AnyOf(tuple(built))
    if kind == "not":
        report.check_keys(cond, path, ("not",))
        return Not(condition(report, features, cond["not"], (*path, "not"), negated=not negated))
    return feature_test(report, features, cond, path, negated)


def feature_test(report: Report, features: Features, cond: dict[Any, Any], path: PathParts,
                 negated: bool) -> FeatureTest:
    """``{feature: F}`` for a bool or event, ``{feature: F, above: a, below: b, hysteresis: h}`` for a number."""
    report.check_keys(cond, path, ("feature", *_THRESHOLDS))
    spec = features.spec(report, cond["feature"], (*path, "feature"))
    unit = f" {spec.unit}" if spec.unit else ""
    if spec.kind != NUMBER:
        present = [k for k in _THRESHOLDS if k in cond]
        if present:
            key = present[0]
            meaning = "true/false; use 'not' for false" if spec.kind == BOOL else "an instant"
            raise report.fail((*path, key), f"expected no threshold: {spec.name} is a {spec.kind} ({meaning}), "
                                            f"found {key}: {_plain(cond[key])}")
        if spec.kind == EVENT and negated:
            raise report.fail((*path, "feature"), f"expected a bool or number feature under 'not', found the event "
                                                  f"{spec.name} (an instant cannot be negated)")
        return FeatureTest(spec.name, spec.kind)
    values = report.plain(cond, schema.CONDITION, path, unit=spec.unit or "value")
    above, below, hysteresis = values["above"], values["below"], values["hysteresis"]
    if "above" not in cond and "below" not in cond:
        raise report.fail(path, f"expected 'above' and/or 'below' for {spec.name} (a number in {spec.unit}), "
                                "found neither")
    if (above is None and "above" in cond) or (below is None and "below" in cond) or hysteresis is None:
        raise Invalid()
    if above is not None and below is not None and not above < below:
        raise report.fail(path, f"expected above < below (true between them; use 'or' for outside), "
                                f"found above: {number_text(above)}, below: {number_text(below)}")
    if above is not None and below is not None and hysteresis * 2 >= below - above:
        report.warn((*path, "hysteresis"), f"{number_text(hysteresis)}{unit} is half the band or more: "
                                           "the condition may never turn off inside the band")
    if spec.limits is not None:
        lo, hi = spec.limits
        span = f"{number_text(lo)}..{number_text(hi)}{unit}"
        if above is not None and above >= hi:
            report.warn((*path, "above"), f"{number_text(above)}{unit} is beyond what {spec.name} can reach "
                                          f"({span}): the condition can never be true")
        if below is not None and below <= lo:
            report.warn((*path, "below"), f"{number_text(below)}{unit} is beyond what {spec.name} can reach "
                                          f"({span}): the condition can never be true")
    return FeatureTest(spec.name, spec.kind, above, below, hysteresis)


def analog_input(report: Report, features: Features, spec_in: dict[Any, Any], path: PathParts,
                 target: Target | None) -> tuple[str, AnalogCurve, float | None]:
    """The feature, response curve and rate limit of an analog rule's `analog` mapping; `target` is its `do`."""
    errors_before = len(report.errors)
    report.check_keys(spec_in, path, schema.ANALOG_INPUT, {k: "it belongs to digital rules" for k in _THRESHOLDS})
    for key in ("feature", "gain"):
        if key not in spec_in:
            report.missing(path, schema.ANALOG_INPUT[key])
    feature = None
    if "feature" in spec_in:
        feature = report.optional(features.spec, report, spec_in["feature"], (*path, "feature"))
        if feature is not None and feature.kind != NUMBER:
            report.error((*path, "feature"), f"expected a number feature, found {feature.name}, a "
                                             f"{feature.kind}: use it in a digital rule ('when')")
            feature = None
    unit = feature.unit if feature else "feature unit"
    gain = None
    if "gain" in spec_in:
        out_unit = "px/s" if target and target[0] == "mouse" else "output"
        gain = report.optional(report.value, spec_in, schema.ANALOG_INPUT["gain"], path, unit=unit, out_unit=out_unit)
        if gain == 0:
            report.warn((*path, "gain"), "0: the rule never moves anything")
    curve = report.plain(spec_in, schema.ANALOG_INPUT, path, unit=unit)
    limits = report.optional(clamp, report, spec_in, path, target)
    if target is not None and target[0] == "mouse" and curve["expo"] and "clamp" not in spec_in:
        report.error((*path, "expo"), "expected a 'clamp' with expo on a mouse rule (expo shapes the output up "
                                      "to the clamp), found none")
    if len(report.errors) > errors_before:
        raise Invalid()
    assert feature is not None and gain is not None and limits is not None
    return feature.name, AnalogCurve(gain=gain, center=curve["center"], deadzone=curve["deadzone"],
                                     expo=curve["expo"], lo=limits[0], hi=limits[1],
                                     invert=curve["invert"]), curve["rate_limit"]


def clamp(report: Report, spec_in: dict[Any, Any], path: PathParts, target: Target | None) -> tuple[float, float]:
    """The output limits: ``clamp: c`` or ``clamp: [low, high]``, within the target's range (its range if absent)."""
    limits = (target[2], target[3]) if target is not None else (-math.inf, math.inf)
    if "clamp" not in spec_in:
        return limits
    value = spec_in["clamp"]
    where = (*path, "clamp")
    expected = "a number > 0 (for [-c, c]) or a list [low, high] with low < high"
    if isinstance(value, list):
        if len(value) != 2:
            raise report.fail(where, f"expected {expected}, found a list of {len(value)}")
        lo = report.check(value[0], Number("a number (the low limit)"), (*where, 0))
        hi = report.check(value[1], Number("a number (the high limit)"), (*where, 1))
        if not lo < hi:
            raise report.fail(where, f"expected {expected}, found [{number_text(lo)}, {number_text(hi)}]")
    else:
        c = report.check(value, Number(expected, above=0.0), where)
        lo, hi = -c, c
    if lo < limits[0] or hi > limits[1]:
        assert target is not None
        span = f"[{number_text(limits[0])}, {number_text(limits[1])}]"
        raise report.fail(where, f"expected a clamp within the range of {target[1]} {span}, "
                                 f"found [{number_text(lo)}, {number_text(hi)}]")
    return lo, hi


def _plain(value: Any) -> str:
    return number_text(value) if isinstance(value, int | float) and not isinstance(value, bool) else found(value)
