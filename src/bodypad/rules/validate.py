"""Checking a parsed profile against the schema (`bodypad.rules.schema`) and building a `Profile`.

Every problem in the file is collected, not just the first: errors make the profile unusable
(`ProfileError` lists them all), warnings (unknown keys, thresholds a body cannot reach) are kept
on the `Profile`. Each message names the path inside the file, what was expected and what was
found, and suggests the nearest name (difflib) for features, targets, layers, modes and keys.
Values are only ever read as data: no string in a profile is evaluated.

Entry points: `load_profile(path)` (read, parse, validate), `profile_from_text(text, source)`,
`validate_files(paths)` (what ``bodypad validate`` calls).
"""

from __future__ import annotations

import difflib
import hashlib
import math
import re
from collections.abc import Iterable, Sequence
from pathlib import Path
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
from bodypad.outputs import BACKENDS, GAMEPAD_TARGETS, target_set
from bodypad.rules import schema as S
from bodypad.rules import targets as T
from bodypad.rules.errors import WARNING, ProfileError, ProfileIssue, path_text, sort_issues
from bodypad.rules.loader import LoadedDocument, PathParts, parse_yaml, read_text
from bodypad.rules.model import (
    Action,
    AllOf,
    AnalogRule,
    AnyOf,
    Condition,
    Control,
    DigitalRule,
    FeatureTest,
    Not,
    Output,
    Profile,
    Rule,
    is_momentary,
)

_NAME = re.compile(r"^[A-Za-z0-9_][A-Za-z0-9_.\-]*$")
_MAX_NAME = 64


class _Invalid(Exception):
    """Internal: the value at hand was reported; stop building this part."""


def found(value: Any) -> str:
    """How a YAML value reads in a message: ``'text'``, ``12``, ``true``, ``a list``, ``nothing (null)``."""
    if value is None:
        return "nothing (null)"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int | float):
        return repr(value)
    if isinstance(value, str):
        return repr(value if len(value) <= 40 else value[:37] + "...")
    if isinstance(value, dict):
        return "a mapping" if value else "an empty mapping"
    if isinstance(value, list):
        return "a list" if value else "an empty list"
    return f"a {type(value).__name__}"


def nearest(name: str, candidates: Iterable[str]) -> str | None:
    """The candidate closest to `name` (difflib ratio >= 0.6), or None."""
    found_ = difflib.get_close_matches(name, list(candidates), n=1, cutoff=0.6)
    return found_[0] if found_ else None


def _did_you_mean(name: str, candidates: Iterable[str]) -> str:
    best = nearest(name, candidates)
    return f" (did you mean {best!r}?)" if best else ""


def _feature_hint(name: str) -> str:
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


def _unit(spec: FeatureSpec) -> str:
    return f" {spec.unit}" if spec.unit else ""


def _number(value: float) -> str:
    return f"{value:g}"


class _Checker:
    """Collects issues for one document and builds the validated values."""

    def __init__(self, doc: LoadedDocument, digest: str = "") -> None:
        self.doc = doc
        self.digest = digest
        self.profile_output: str | None = None
        self.errors: list[ProfileIssue] = []
        self.warnings: list[ProfileIssue] = []
        self.gesture_files: dict[str, str] = {}
        self.gesture_features: dict[str, FeatureSpec] = {}

    # ------------------------------------------------------------------ reporting
    def _issue(self, path: PathParts, message: str, severity: str) -> ProfileIssue:
        return ProfileIssue(self.doc.source, path_text(path), message, self.doc.lines.line(path), severity)

    def error(self, path: PathParts, message: str) -> None:
        self.errors.append(self._issue(path, message, "error"))

    def fail(self, path: PathParts, message: str) -> _Invalid:
        self.error(path, message)
        return _Invalid()

    def warn(self, path: PathParts, message: str) -> None:
        self.warnings.append(self._issue(path, message, WARNING))

    def check_keys(self, mapping: dict[Any, Any], path: PathParts, allowed: Iterable[str],
                   elsewhere: dict[str, str] | None = None) -> None:
        """Warn about keys not in `allowed`; `elsewhere` explains keys that belong to another kind of mapping."""
        allowed = list(allowed)
        for key in mapping:
            text = str(key)
            if text in allowed:
                continue
            if elsewhere and text in elsewhere:
                self.warn((*path, text), f"ignored: {elsewhere[text]}")
            else:
                self.warn((*path, text), f"unknown key, ignored{_did_you_mean(text, allowed)}")

    # ------------------------------------------------------------------ plain values
    def mapping(self, value: Any, path: PathParts, expected: str) -> dict[Any, Any]:
        if not isinstance(value, dict):
            raise self.fail(path, f"expected {expected}, found {found(value)}")
        return value

    def text(self, value: Any, path: PathParts, expected: str) -> str:
        if not isinstance(value, str) or not value.strip():
            raise self.fail(path, f"expected {expected}, found {found(value)}")
        return value

    def number(self, value: Any, path: PathParts, expected: str, *, minimum: float | None = None,
               maximum: float | None = None, above: float | None = None) -> float:
        """A finite int/float (not a boolean) within the bounds; `above` is an exclusive lower bound."""
        ok = isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value)
        if ok and minimum is not None and value < minimum:
            ok = False
        if ok and maximum is not None and value > maximum:
            ok = False
        if ok and above is not None and not value > above:
            ok = False
        if not ok:
            raise self.fail(path, f"expected {expected}, found {found(value)}")
        return float(value)

    def duration(self, rule: dict[Any, Any], key: str, path: PathParts, *, positive: bool = False) -> float | None:
        if key not in rule:
            return None
        if positive:
            return self.number(rule[key], (*path, key), "a duration in seconds (> 0)", above=0.0)
        return self.number(rule[key], (*path, key), "a duration in seconds (>= 0)", minimum=0.0)

    def boolean(self, value: Any, path: PathParts) -> bool:
        if not isinstance(value, bool):
            raise self.fail(path, f"expected true or false, found {found(value)}")
        return value

    def optional(self, fn: Any, *args: Any, **kwargs: Any) -> Any:
        """Run a check; return None instead of raising when it reported a problem."""
        try:
            return fn(*args, **kwargs)
        except _Invalid:
            return None

    # ------------------------------------------------------------------ the document
    def profile(self) -> Profile:
        data = self.doc.data
        if data is None:
            raise ProfileError([self._issue((), (
                f"expected a profile (a mapping with {S.VERSION_KEY}: {S.SCHEMA_VERSION} and rules), "
                "found an empty document"), "error")])
        if not isinstance(data, dict):
            raise ProfileError([self._issue((), (
                f"expected a profile (a mapping with {S.VERSION_KEY}: {S.SCHEMA_VERSION} and rules), "
                f"found {found(data)}"), "error")])
        self.check_keys(data, (), S.TOP_LEVEL)
        version = self.optional(self.version, data)
        name = Path(self.doc.source).stem
        if "name" in data:
            name = self.optional(self.text, data["name"], ("name",), "a profile name (text)") or name
        description = ""
        if "description" in data:
            description = self.optional(self.text, data["description"], ("description",), "text") or ""
        layers = self.optional(self.layers, data) or (S.DEFAULT_LAYER,)
        declared = "layers" in data
        self.profile_output = None
        if "output" in data:
            self.profile_output = self.optional(self.output_backend, data["output"], ("output",))
        if "gestures" in data:
            self.gestures(data["gestures"])
        rules = self.rules(data, layers, declared)
        hotkeys = self.hotkeys(data, layers, declared, rules) if "hotkeys" in data else {}
        if self.errors:
            raise ProfileError(self.errors, self.warnings)
        return Profile(name=name, rules=tuple(rules), layers=tuple(layers), hotkeys=hotkeys,
                       output=self.profile_output, description=description,
                       version=version or S.SCHEMA_VERSION, source=self.doc.source, digest=self.digest,
                       warnings=sort_issues(self.warnings), gestures=dict(self.gesture_files))

    def version(self, data: dict[Any, Any]) -> int:
        supported = ", ".join(str(v) for v in S.SUPPORTED_VERSIONS)
        if S.VERSION_KEY not in data:
            raise self.fail((), f"expected a {S.VERSION_KEY!r} key (the schema version: write "
                                f"`{S.VERSION_KEY}: {S.SCHEMA_VERSION}` at the top), found none")
        value = data[S.VERSION_KEY]
        if isinstance(value, bool) or not isinstance(value, int) or value not in S.SUPPORTED_VERSIONS:
            newer = " (written for a newer bodypad? upgrade it)" if isinstance(value, int) and not isinstance(
                value, bool) and value > max(S.SUPPORTED_VERSIONS) else ""
            raise self.fail((S.VERSION_KEY,), f"expected the schema version ({supported}), found {found(value)}"
                                              f"{newer}")
        return value

    def layers(self, data: dict[Any, Any]) -> tuple[str, ...] | None:
        if "layers" not in data:
            return None
        value = data["layers"]
        if not isinstance(value, list) or not value:
            raise self.fail(("layers",), f"expected a list of layer names, found {found(value)}")
        names: list[str] = []
        for index, item in enumerate(value):
            path: PathParts = ("layers", index)
            try:
                layer = self.name(item, path, "a layer name")
            except _Invalid:
                continue
            if layer in names:
                self.error(path, f"expected unique layer names, found {layer!r} again")
                continue
            names.append(layer)
        return tuple(names) or None

    def gestures(self, value: Any) -> None:
        """``gestures: {NAME: FILE}``: each file a gesture model holding NAME; declares NAME's features."""
        from bodypad.analysis.errors import AnalysisError
        from bodypad.learned.gestures import GestureModel

        try:
            mapping = self.mapping(value, ("gestures",), "a mapping of gesture name to model file "
                                                        "(e.g. wave: gestures/wave.npz)")
        except _Invalid:
            return
        source = Path(self.doc.source)
        base = source.parent if source.is_file() else Path.cwd()
        models: dict[Path, Any] = {}
        for raw_name, file in mapping.items():
            path: PathParts = ("gestures", str(raw_name))
            try:
                name = self.name(raw_name, path, "a gesture name")
                if "." in name or name.endswith(GESTURE_DISTANCE_SUFFIX):
                    raise self.fail(path, f"expected a gesture name without dots that does not end in "
                                          f"{GESTURE_DISTANCE_SUFFIX}, found {found(name)}")
                text = self.text(file, path, "the path of a gesture model file (.npz from `bodypad learn-gesture`)")
            except _Invalid:
                continue
            file_path = (base / Path(text).expanduser()).resolve()
            if not file_path.is_file():
                self.error(path, f"expected a gesture model file (from `bodypad learn-gesture`), found {found(text)}: "
                                 f"no such file (relative paths start at {base})")
                continue
            if file_path not in models:
                try:
                    models[file_path] = GestureModel.load(file_path)
                except AnalysisError as exc:
                    models[file_path] = exc
            model = models[file_path]
            if isinstance(model, AnalysisError):
                self.error(path, f"expected a gesture model file, found {found(text)}: {model}")
                continue
            if name not in model.examples:
                self.error(path, f"expected a gesture that {text} holds ({', '.join(model.examples)}), found "
                                 f"{found(name)}{_did_you_mean(name, model.examples)}")
                continue
            event, distance = f"{GESTURE_PREFIX}{name}", f"{GESTURE_PREFIX}{name}{GESTURE_DISTANCE_SUFFIX}"
            self.gesture_files[name] = str(file_path)
            self.gesture_features[event] = FeatureSpec(event, EVENT, "", f"the learned gesture {name} was recognised")
            self.gesture_features[distance] = FeatureSpec(
                distance, NUMBER, "", f"distance of the last window to the nearest {name} example, in units of its "
                "rejection threshold (below 1: recognised)", (0.0, math.inf))

    def name(self, value: Any, path: PathParts, what: str) -> str:
        if not isinstance(value, str) or not _NAME.match(value) or len(value) > _MAX_NAME:
            raise self.fail(path, f"expected {what} (letters, digits, _ . -; at most {_MAX_NAME}), "
                                  f"found {found(value)}")
        return value

    # ------------------------------------------------------------------ rules
    def rules(self, data: dict[Any, Any], layers: Sequence[str], declared: bool) -> list[Rule]:
        if "rules" not in data:
            self.error((), "expected a 'rules' key (the list of rules), found none")
            return []
        value = data["rules"]
        if not isinstance(value, list) or not value:
            self.error(("rules",), f"expected a list of rules, found {found(value)}")
            return []
        rules: list[Rule] = []
        first_seen: dict[str, int] = {}
        for index, item in enumerate(value):
            path: PathParts = ("rules", index)
            try:
                rule = self.rule(item, path, layers, declared)
            except _Invalid:
                rule = None
            name = item.get("name") if isinstance(item, dict) else None
            if isinstance(name, str):
                if name in first_seen:
                    self.error((*path, "name"), f"expected a unique rule name, found {name!r} again "
                                                f"(first at rules[{first_seen[name]}])")
                    continue
                first_seen[name] = index
            if rule is not None:
                rules.append(rule)
        self.conflicts(rules)
        return rules

    def rule(self, item: Any, path: PathParts, layers: Sequence[str], declared: bool) -> Rule:
        rule = self.mapping(item, path, "a rule (a mapping with name, when or analog, and do)")
        if "name" not in rule:
            raise self.fail(path, "expected a 'name' key (a unique name for the rule), found none")
        name = self.name(rule["name"], (*path, "name"), "a rule name")
        if "when" in rule and "analog" in rule:
            raise self.fail(path, "expected either 'when' (a digital rule) or 'analog' (an analog rule), found both")
        if "when" not in rule and "analog" not in rule:
            raise self.fail(path, "expected either 'when' (a digital rule) or 'analog' (an analog rule), "
                                  "found neither")
        description = ""
        if "description" in rule:
            description = self.optional(self.text, rule["description"], (*path, "description"), "text") or ""
        rule_layers = self.optional(self.rule_layers, rule, path, layers, declared)
        output = self.profile_output
        if "output" in rule:
            output = self.optional(self.output_backend, rule["output"], (*path, "output"))
        if "when" in rule:
            analog_only = {k: "it belongs to analog rules (with 'analog')" for k in S.ANALOG_RULE
                           if k not in S.DIGITAL_RULE}
            analog_only.update({k: "it belongs inside 'analog' of an analog rule" for k in S.ANALOG_INPUT
                                if k not in S.DIGITAL_RULE})
            self.check_keys(rule, path, S.DIGITAL_RULE, analog_only)
            return self.digital(rule, path, name, description, rule_layers, layers, output)
        digital_only = {k: "it applies to digital rules (with 'when') only" for k in S.DIGITAL_RULE
                        if k not in S.ANALOG_RULE}
        digital_only.update({k: "it belongs inside 'analog'" for k in S.ANALOG_INPUT if k not in S.ANALOG_RULE})
        self.check_keys(rule, path, S.ANALOG_RULE, digital_only)
        return self.analog(rule, path, name, description, rule_layers, output)

    def output_backend(self, value: Any, path: PathParts) -> str:
        if isinstance(value, str) and value in BACKENDS:
            return value
        hint = _did_you_mean(value, BACKENDS) if isinstance(value, str) else ""
        raise self.fail(path, f"expected an output ({', '.join(BACKENDS)}), found {found(value)}{hint}")

    def on_output(self, output: str | None, device: str, target: str, path: PathParts, rule: dict[Any, Any]) -> None:
        """Check that `output` (when one is named) accepts this device's `target`."""
        if output is None:
            return
        targets = target_set(output)
        # names overlap between devices (key "a", gamepad button "a"): a gamepad output has axes, a
        # keyboard and mouse output has the pointer
        if device == "mouse" and target in S.MOUSE_AXES:
            ok = targets.pointer
        elif device == "gamepad":
            names = targets.names("axis") if target in GAMEPAD_TARGETS.axes else targets.names("button")
            ok = bool(targets.axes) and target in names
        else:
            ok = targets.pointer and target in targets.names("button")
        if ok:
            return
        where = "this rule's 'output'" if "output" in rule else "the profile's 'output'"
        shown = f"mouse {target}" if device == "mouse" and target in S.MOUSE_AXES else repr(target)
        self.error(path, f"expected a target that output {output!r} ({targets.label}) has, found {shown}, a "
                         f"{device} target: name another output in {where}")

    def rule_layers(self, rule: dict[Any, Any], path: PathParts, layers: Sequence[str],
                    declared: bool) -> tuple[str, ...] | None:
        if "layers" not in rule:
            return None
        value = rule["layers"]
        items = [value] if isinstance(value, str) else value
        if not isinstance(items, list) or not items:
            raise self.fail((*path, "layers"), f"expected a layer name or a list of them, found {found(value)}")
        out: list[str] = []
        for index, layer in enumerate(items):
            where: PathParts = (*path, "layers") if isinstance(value, str) else (*path, "layers", index)
            out.append(self.layer_ref(layer, where, layers, declared))
        return tuple(dict.fromkeys(out))

    def layer_ref(self, value: Any, path: PathParts, layers: Sequence[str], declared: bool) -> str:
        if isinstance(value, str) and value in layers:
            return value
        if not declared:
            raise self.fail(path, f"expected a layer declared in a top-level 'layers' list, found {found(value)} "
                                  "(declare it: layers: [...])")
        hint = _did_you_mean(value, layers) if isinstance(value, str) else ""
        raise self.fail(path, f"expected a declared layer ({', '.join(layers)}), found {found(value)}{hint}")

    # ------------------------------------------------------------------ digital rules
    def digital(self, rule: dict[Any, Any], path: PathParts, name: str, description: str,
                rule_layers: tuple[str, ...] | None, layers: Sequence[str], output: str | None) -> DigitalRule:
        errors_before = len(self.errors)
        when = self.optional(self.condition, rule["when"], (*path, "when"))
        if "do" not in rule:
            self.error(path, "expected a 'do' key (what the rule sends: key, mouse_button, gamepad_button, "
                             "layer, pause or recenter), found none")
            action = None
        else:
            action = self.optional(self.digital_action, rule["do"], (*path, "do"), layers, S.DIGITAL_ACTION)
            if isinstance(action, Output):
                kind = next(k for k in S.OUTPUT_ACTIONS if k in rule["do"])
                self.on_output(output, action.device, action.target, (*path, "do", kind), rule)
            elif isinstance(action, Control):
                if "output" in rule:
                    self.warn((*path, "output"), f"ignored: a {action.command.replace('_', ' ')} action is done "
                                                 "by the engine, not sent to an output")
                output = None
        for_s = self.optional(self.duration, rule, "for_s", path)
        release_after_s = self.optional(self.duration, rule, "release_after_s", path)
        cooldown_s = self.optional(self.duration, rule, "cooldown_s", path)
        group = None
        if "cooldown_group" in rule:
            group = self.optional(self.name, rule["cooldown_group"], (*path, "cooldown_group"), "a group name")
        repeat_s = self.optional(self.duration, rule, "repeat_s", path, positive=True)
        repeat_delay_s = self.optional(self.duration, rule, "repeat_delay_s", path, positive=True)
        momentary = when is not None and is_momentary(when)
        mode = self.optional(self.mode, rule, path, when, action, momentary)
        if mode is not None and mode != "repeat":
            for key in ("repeat_s", "repeat_delay_s"):
                if key in rule:
                    self.error((*path, key), f"expected no {key} with mode {mode} (it applies to mode repeat), "
                                             f"found {found(rule[key])}")
        if mode == "repeat" and "repeat_s" not in rule:
            self.error(path, "expected a 'repeat_s' key (seconds between strokes) for mode repeat, found none")
        if momentary and for_s:
            self.error((*path, "for_s"), f"expected 0 for a rule on an event (an instant cannot last), "
                                         f"found {found(rule['for_s'])}")
        if len(self.errors) > errors_before or when is None or action is None or mode is None:
            raise _Invalid()
        return DigitalRule(name=name, when=when, action=action, mode=mode, for_s=for_s or 0.0,
                           release_after_s=release_after_s or 0.0, cooldown_s=cooldown_s or 0.0, cooldown_group=group,
                           repeat_s=repeat_s, repeat_delay_s=repeat_delay_s, layers=rule_layers, output=output,
                           description=description, path=path_text(path))

    def mode(self, rule: dict[Any, Any], path: PathParts, when: Condition | None, action: Action | None,
             momentary: bool) -> str:
        if "mode" not in rule:
            return "tap" if momentary or isinstance(action, Control) else "hold"
        value = rule["mode"]
        if not isinstance(value, str) or value not in S.MODES:
            hint = _did_you_mean(value, S.MODES) if isinstance(value, str) else ""
            raise self.fail((*path, "mode"), f"expected one of {', '.join(S.MODES)}, found {found(value)}{hint}")
        if isinstance(action, Control) and value != "tap":
            raise self.fail((*path, "mode"), f"expected tap (or no mode) for a {action.command.replace('_', ' ')} "
                                             f"action, which happens once per activation, found {value!r}")
        if momentary and value not in S.EVENT_MODES:
            event = _first_event(when) if when is not None else "an event"
            raise self.fail((*path, "mode"), f"expected {' or '.join(S.EVENT_MODES)} for a rule on the event "
                                             f"{event} (an instant), found {value!r}")
        return value

    def condition(self, value: Any, path: PathParts, *, negated: bool = False) -> Condition:
        cond = self.mapping(value, path, "a condition (a mapping with feature, and, or or not)")
        kinds = [k for k in S.CONDITION_KINDS if k in cond]
        if len(kinds) != 1:
            what = "none" if not kinds else " and ".join(repr(k) for k in kinds)
            self.check_keys(cond, path, S.CONDITION)
            raise self.fail(path, f"expected exactly one of 'feature', 'and', 'or' or 'not', found {what}")
        kind = kinds[0]
        if kind in ("and", "or"):
            self.check_keys(cond, path, (kind,), {k: f"thresholds belong in each condition inside '{kind}'"
                                                  for k in ("above", "below", "hysteresis")})
            items = cond[kind]
            if not isinstance(items, list) or not items:
                raise self.fail((*path, kind), f"expected a list of conditions, found {found(items)}")
            built: list[Condition] = []
            failed = False
            for index, item in enumerate(items):
                try:
                    built.append(self.condition(item, (*path, kind, index), negated=negated))
                except _Invalid:
                    failed = True
            if failed:
                raise _Invalid()
            return AllOf(tuple(built)) if kind == "and" else AnyOf(tuple(built))
        if kind == "not":
            self.check_keys(cond, path, ("not",))
            return Not(self.condition(cond["not"], (*path, "not"), negated=not negated))
        return self.feature_test(cond, path, negated)

    def feature_test(self, cond: dict[Any, Any], path: PathParts, negated: bool) -> FeatureTest:
        self.check_keys(cond, path, ("feature", "above", "below", "hysteresis"))
        spec = self.feature(cond["feature"], (*path, "feature"))
        unit = _unit(spec)
        present = [k for k in ("above", "below", "hysteresis") if k in cond]
        if spec.kind != NUMBER:
            if present:
                key = present[0]
                meaning = "true/false; use 'not' for false" if spec.kind == BOOL else "an instant"
                raise self.fail((*path, key), f"expected no threshold: {spec.name} is a {spec.kind} ({meaning}), "
                                              f"found {key}: {_plain(cond[key])}")
            if spec.kind == EVENT and negated:
                raise self.fail((*path, "feature"), f"expected a bool or number feature under 'not', found the event "
                                                    f"{spec.name} (an instant cannot be negated)")
            return FeatureTest(spec.name, spec.kind)
        above = below = None
        if "above" in cond:
            above = self.optional(self.number, cond["above"], (*path, "above"), f"a number ({spec.unit or 'value'})")
        if "below" in cond:
            below = self.optional(self.number, cond["below"], (*path, "below"), f"a number ({spec.unit or 'value'})")
        hysteresis = 0.0
        if "hysteresis" in cond:
            hysteresis = self.optional(self.number, cond["hysteresis"], (*path, "hysteresis"),
                                       f"a number >= 0 ({spec.unit or 'value'})", minimum=0.0)
        if "above" not in cond and "below" not in cond:
            raise self.fail(path, f"expected 'above' and/or 'below' for {spec.name} (a number in {spec.unit}), "
                                  "found neither")
        if (above is None and "above" in cond) or (below is None and "below" in cond) or hysteresis is None:
            raise _Invalid()
        if above is not None and below is not None and not above < below:
            raise self.fail(path, f"expected above < below (true between them; use 'or' for outside), "
                                  f"found above: {_number(above)}, below: {_number(below)}")
        if above is not None and below is not None and hysteresis * 2 >= below - above:
            self.warn((*path, "hysteresis"), f"{_number(hysteresis)}{unit} is half the band or more: "
                                             "the condition may never turn off inside the band")
        if spec.limits is not None:
            lo, hi = spec.limits
            span = f"{_number(lo)}..{_number(hi)}{unit}"
            if above is not None and above >= hi:
                self.warn((*path, "above"), f"{_number(above)}{unit} is beyond what {spec.name} can reach "
                                            f"({span}): the condition can never be true")
            if below is not None and below <= lo:
                self.warn((*path, "below"), f"{_number(below)}{unit} is beyond what {spec.name} can reach "
                                            f"({span}): the condition can never be true")
        return FeatureTest(spec.name, spec.kind, above, below, hysteresis)

    def feature(self, value: Any, path: PathParts) -> FeatureSpec:
        if isinstance(value, str) and value in FEATURES:
            return FEATURES[value]
        if isinstance(value, str) and value in self.gesture_features:
            return self.gesture_features[value]
        hint = _feature_hint(value) if isinstance(value, str) else ""
        if isinstance(value, str) and value.startswith(GESTURE_PREFIX):
            gesture = value.removeprefix(GESTURE_PREFIX).removesuffix(GESTURE_DISTANCE_SUFFIX)
            if gesture in self.gesture_files:
                hint = _did_you_mean(value, self.gesture_features)
            else:
                best = nearest(gesture, self.gesture_files)
                hint = (f" (did you mean the declared {GESTURE_PREFIX}{best}? or " if best else " (") + (
                    f"declare the learned gesture at the top: gestures: {{{gesture}: FILE.npz}})")
        raise self.fail(path, f"expected a feature name (`bodypad features` lists them), found {found(value)}{hint}")

    def digital_action(self, value: Any, path: PathParts, layers: Sequence[str], table: dict[str, S.Key]) -> Action:
        names = ", ".join(table)
        do = self.mapping(value, path, f"an output (a mapping such as {{key: w}}: {names})")
        kinds = [k for k in table if k in do]
        analog = [k for k in S.ANALOG_ACTION if k in do]
        if not kinds:
            outputs = [k for k in S.OUTPUT_ACTIONS if k in do]
            if outputs and table is S.HOTKEY_ACTION:
                raise self.fail((*path, outputs[0]), f"expected one of {names}, found {outputs[0]!r} (a hotkey runs "
                                                     "an engine action; it cannot send input)")
            if analog:
                raise self.fail((*path, analog[0]), f"expected one of {names} in a digital rule, found "
                                                    f"{analog[0]!r} (an analog output: use 'analog' instead of "
                                                    "'when')")
            self.check_keys(do, path, table)
            raise self.fail(path, f"expected one of {names}, found none")
        self.check_keys(do, path, table, {k: "it is an analog output" for k in S.ANALOG_ACTION})
        if len(kinds) > 1:
            raise self.fail(path, f"expected one of {names}, found {' and '.join(repr(k) for k in kinds)}")
        kind = kinds[0]
        where = (*path, kind)
        target = do[kind]
        if kind == "layer":
            return Control("layer", self.layer_ref(target, where, layers, True))
        if kind == "pause":
            if target is True:
                return Control("pause")
            if target is False:
                return Control("resume")
            if target == "toggle":
                return Control("toggle_pause")
            raise self.fail(where, f"expected true (pause), false (resume) or toggle, found {found(target)}")
        if kind == "recenter":
            if target is not True:
                raise self.fail(where, f"expected true, found {found(target)}")
            return Control("recenter")
        return self.output(kind, target, where)

    def output(self, kind: str, value: Any, path: PathParts) -> Output:
        if isinstance(value, int) and not isinstance(value, bool) and 0 <= value <= 9:
            value = str(value)  # `key: 1` means the digit key
        if isinstance(value, bool):
            raise self.fail(path, f"expected a name, found {found(value)} (YAML reads yes/no/on/off as true/false: "
                                  "put the name in quotes)")
        if not isinstance(value, str) or not value.strip():
            raise self.fail(path, f"expected a name, found {found(value)}")
        check = {"key": T.keyboard_key, "mouse_button": T.mouse_button, "gamepad_button": T.gamepad_button}[kind]
        device = {"key": "keyboard", "mouse_button": "mouse", "gamepad_button": "gamepad"}[kind]
        try:
            return Output(device, check(value))
        except T.TargetError as exc:
            hint = f" ({exc.hint})" if exc.hint else ""
            raise self.fail(path, f"expected {exc.expected}, found {found(value)}{hint}") from None

    # ------------------------------------------------------------------ analog rules
    def analog(self, rule: dict[Any, Any], path: PathParts, name: str, description: str,
               rule_layers: tuple[str, ...] | None, output: str | None) -> AnalogRule:
        where: PathParts = (*path, "analog")
        errors_before = len(self.errors)
        try:
            spec_in = self.mapping(rule["analog"], where, "the analog input (a mapping with feature, gain, ...)")
        except _Invalid:
            spec_in = None
        target = None
        if "do" not in rule:
            self.error(path, "expected a 'do' key (where the value goes: mouse or gamepad_axis), found none")
        else:
            target = self.optional(self.analog_action, rule["do"], (*path, "do"))
            if target is not None:
                kind = next(k for k in S.ANALOG_ACTION if k in rule["do"])
                self.on_output(output, target[0], target[1], (*path, "do", kind), rule)
        if spec_in is None:
            raise _Invalid()
        self.check_keys(spec_in, where, S.ANALOG_INPUT, {k: "it belongs to digital rules" for k in
                                                         ("above", "below", "hysteresis")})
        for key in ("feature", "gain"):
            if key not in spec_in:
                self.error(where, f"expected a {key!r} key ({S.ANALOG_INPUT[key].help}), found none")
        feature = None
        if "feature" in spec_in:
            feature = self.optional(self.feature, spec_in["feature"], (*where, "feature"))
            if feature is not None and feature.kind != NUMBER:
                self.error((*where, "feature"), f"expected a number feature, found {feature.name}, a "
                                                f"{feature.kind}: use it in a digital rule ('when')")
                feature = None
        unit = feature.unit if feature else "feature unit"
        gain = None
        if "gain" in spec_in:
            out_unit = "px/s" if target and target[0] == "mouse" else "output"
            gain = self.optional(self.number, spec_in["gain"], (*where, "gain"), f"a number ({out_unit} per {unit})")
            if gain == 0:
                self.warn((*where, "gain"), "0: the rule never moves anything")
        center = self.optional(self.number, spec_in.get("center", 0.0), (*where, "center"), f"a number ({unit})")
        dead = self.optional(self.number, spec_in.get("deadzone", 0.0), (*where, "deadzone"),
                             f"a number >= 0 ({unit})", minimum=0.0)
        expo = self.optional(self.number, spec_in.get("expo", 0.0), (*where, "expo"), "a number from 0 to 1",
                             minimum=0.0, maximum=1.0)
        invert = self.optional(self.boolean, spec_in.get("invert", False), (*where, "invert"))
        rate = None
        if "rate_limit" in spec_in:
            rate = self.optional(self.number, spec_in["rate_limit"], (*where, "rate_limit"),
                                 "a number > 0 (output units per second)", above=0.0)
        clamp = self.optional(self.clamp, spec_in, where, target)
        if target is not None and target[0] == "mouse" and expo and "clamp" not in spec_in:
            self.error((*where, "expo"), "expected a 'clamp' with expo on a mouse rule (expo shapes the output up "
                                         "to the clamp), found none")
        if len(self.errors) > errors_before or None in (feature, gain, center, dead, expo, invert, clamp, target):
            raise _Invalid()
        assert feature is not None and target is not None and clamp is not None and gain is not None
        curve = AnalogCurve(gain=gain, center=center, deadzone=dead, expo=expo, lo=clamp[0], hi=clamp[1],
                            invert=invert)
        return AnalogRule(name=name, feature=feature.name, curve=curve, device=target[0], target=target[1],
                          rate_limit=rate, layers=rule_layers, output=output, description=description,
                          path=path_text(path))

    def clamp(self, spec_in: dict[Any, Any], path: PathParts,
              target: tuple[str, str, float, float] | None) -> tuple[float, float]:
        limits = (target[2], target[3]) if target is not None else (-math.inf, math.inf)
        if "clamp" not in spec_in:
            return limits
        value = spec_in["clamp"]
        where = (*path, "clamp")
        expected = "a number > 0 (for [-c, c]) or a list [low, high] with low < high"
        if isinstance(value, list):
            if len(value) != 2:
                raise self.fail(where, f"expected {expected}, found a list of {len(value)}")
            lo = self.number(value[0], (*where, 0), "a number (the low limit)")
            hi = self.number(value[1], (*where, 1), "a number (the high limit)")
            if not lo < hi:
                raise self.fail(where, f"expected {expected}, found [{_number(lo)}, {_number(hi)}]")
        else:
            c = self.number(value, where, expected, above=0.0)
            lo, hi = -c, c
        if lo < limits[0] or hi > limits[1]:
            assert target is not None
            span = f"[{_number(limits[0])}, {_number(limits[1])}]"
            raise self.fail(where, f"expected a clamp within the range of {target[1]} {span}, "
                                   f"found [{_number(lo)}, {_number(hi)}]")
        return lo, hi

    def analog_action(self, value: Any, path: PathParts) -> tuple[str, str, float, float]:
        names = ", ".join(S.ANALOG_ACTION)
        do = self.mapping(value, path, f"an analog output (a mapping such as {{mouse: x}}: {names})")
        kinds = [k for k in S.ANALOG_ACTION if k in do]
        digital = [k for k in S.DIGITAL_ACTION if k in do]
        if not kinds:
            if digital:
                raise self.fail((*path, digital[0]), f"expected one of {names} in an analog rule, found "
                                                     f"{digital[0]!r} (a digital output: use 'when' instead of "
                                                     "'analog')")
            self.check_keys(do, path, S.ANALOG_ACTION)
            raise self.fail(path, f"expected one of {names}, found none")
        self.check_keys(do, path, S.ANALOG_ACTION, {k: "it is a digital output" for k in S.DIGITAL_ACTION})
        if len(kinds) > 1:
            raise self.fail(path, f"expected one of {names}, found {' and '.join(repr(k) for k in kinds)}")
        kind = kinds[0]
        target = do[kind]
        if kind == "mouse":
            if target not in S.MOUSE_AXES:
                hint = _did_you_mean(target, S.MOUSE_AXES) if isinstance(target, str) else ""
                raise self.fail((*path, kind), f"expected x or y, found {found(target)}{hint}")
            return ("mouse", target, -math.inf, math.inf)
        if not isinstance(target, str):
            raise self.fail((*path, kind), f"expected a gamepad axis name, found {found(target)}")
        try:
            axis, low, high = T.gamepad_axis(target)
        except T.TargetError as exc:
            hint = f" ({exc.hint})" if exc.hint else ""
            raise self.fail((*path, kind), f"expected {exc.expected}, found {found(target)}{hint}") from None
        return ("gamepad", axis, low, high)

    # ------------------------------------------------------------------ across rules
    def conflicts(self, rules: list[Rule]) -> None:
        """One absolute axis per layer; one device per target name (events carry names, not devices)."""
        axes: dict[str, list[AnalogRule]] = {}
        devices: dict[str, tuple[str, Rule]] = {}
        outputs: dict[str, Rule] = {}
        for rule in rules:
            key = _route_key(rule)
            if key is not None:
                first = outputs.setdefault(key, rule)
                if first.output != rule.output:
                    shown = "mouse motion" if key == "\0mouse" else repr(key)
                    self.error(_path_parts(rule.path, "output" if rule.output else "do"), (
                        f"expected {shown} sent to one output, found {_output_text(rule.output)} here and "
                        f"{_output_text(first.output)} in {first.path} ({first.name!r}): give them the same output"))
            if isinstance(rule, AnalogRule) and rule.device == "gamepad":
                for other in axes.get(rule.target, []):
                    if _share_layer(rule.layers, other.layers):
                        self.error(_path_parts(rule.path, "do", "gamepad_axis"), (
                            f"expected each gamepad axis driven by one rule per layer, found {rule.target!r} "
                            f"again (also {other.path}, {other.name!r}): give them different layers"))
                        break
                axes.setdefault(rule.target, []).append(rule)
            if isinstance(rule, DigitalRule) and isinstance(rule.action, Output):
                target, device = rule.action.target, rule.action.device
                seen = devices.get(target)
                if seen is not None and {seen[0], device} == {"keyboard", "gamepad"}:
                    self.error(_path_parts(rule.path, "do"), (
                        f"expected {target!r} on one device per profile, found it as a {device} target here and "
                        f"as a {seen[0]} target in {seen[1].path} ({seen[1].name!r}): split them into two profiles"))
                devices.setdefault(target, (device, rule))

    def hotkeys(self, data: dict[Any, Any], layers: Sequence[str], declared: bool,
                rules: list[Rule]) -> dict[str, Control]:
        value = data["hotkeys"]
        try:
            mapping = self.mapping(value, ("hotkeys",), "a mapping of key name to action (e.g. f9: {pause: toggle})")
        except _Invalid:
            return {}
        sent = {rule.action.target: rule for rule in rules
                if isinstance(rule, DigitalRule) and isinstance(rule.action, Output) and rule.device == "keyboard"}
        out: dict[str, Control] = {}
        for raw_key, action_value in mapping.items():
            path: PathParts = ("hotkeys", str(raw_key))
            try:
                key = self.output("key", raw_key, path).target
                action = self.digital_action(action_value, path, layers, S.HOTKEY_ACTION)
            except _Invalid:
                continue
            assert isinstance(action, Control)
            if key in sent:
                self.error(path, f"expected a key the profile does not send, found {key!r}, which rule "
                                 f"{sent[key].name!r} presses: choose another key")
                continue
            if key in out:
                self.error(path, f"expected each hotkey once, found {key!r} again (another spelling of it)")
                continue
            out[key] = action
        return out


def _route_key(rule: Rule) -> str | None:
    if isinstance(rule, DigitalRule):
        return rule.action.target if isinstance(rule.action, Output) else None
    return rule.target if rule.device == "gamepad" else "\0mouse"


def _output_text(output: str | None) -> str:
    return f"output {output!r}" if output else "the default output"


def _first_event(condition: Condition) -> str:
    if isinstance(condition, FeatureTest):
        return condition.feature if condition.kind == EVENT else ""
    items = (condition.item,) if isinstance(condition, Not) else condition.items
    for item in items:
        name = _first_event(item)
        if name:
            return name
    return ""


def _plain(value: Any) -> str:
    return _number(value) if isinstance(value, int | float) and not isinstance(value, bool) else found(value)


def _share_layer(a: tuple[str, ...] | None, b: tuple[str, ...] | None) -> bool:
    return a is None or b is None or bool(set(a) & set(b))


def _path_parts(rule_path: str, *more: str) -> PathParts:
    match = re.fullmatch(r"rules\[(\d+)\]", rule_path)
    return ("rules", int(match.group(1)), *more) if match else more


# ---------------------------------------------------------------------- entry points

def validate_document(doc: LoadedDocument, digest: str = "") -> Profile:
    """The `Profile` for a parsed document; `ProfileError` listing every error otherwise."""
    return _Checker(doc, digest).profile()


def profile_from_text(text: str, source: str = "<profile>") -> Profile:
    """Parse and validate profile text; `source` names it in messages. `Profile.digest` is the text's SHA-256."""
    digest = hashlib.sha256(text.encode("utf-8")).hexdigest()
    return validate_document(parse_yaml(text, source), digest)


def load_profile(path: str | Path) -> Profile:
    """Read, parse and validate the profile at `path`; `ProfileError` (a `BodypadError`) when it is not usable."""
    return profile_from_text(read_text(path), str(path))


def validate_files(paths: Iterable[str | Path]) -> tuple[bool, list[str]]:
    """Validate each profile; ``(all_valid, lines)`` with one line per error or warning, and one per valid file.

    This is ``bodypad validate PROFILE...``: exit 0 when `all_valid`, else 1; print each line.
    """
    ok = True
    lines: list[str] = []
    for path in paths:
        try:
            profile = load_profile(path)
        except ProfileError as exc:
            ok = False
            lines.extend(exc.lines())
            continue
        lines.extend(str(w) for w in profile.warnings)
        kinds = sum(isinstance(r, DigitalRule) for r in profile.rules), sum(isinstance(r, AnalogRule)
                                                                            for r in profile.rules)
        layers = f", layers: {', '.join(profile.layers)}" if len(profile.layers) > 1 else ""
        warned = f", {len(profile.warnings)} warning{'s' if len(profile.warnings) != 1 else ''}" \
            if profile.warnings else ""
        lines.append(f"{path}: valid ({kinds[0]} digital and {kinds[1]} analog rules{layers}{warned})")
    return ok, lines
