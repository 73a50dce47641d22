"""Checking a whole profile against the schema (`bodypad.rules.schema`) and building a `Profile`.

Every problem in the file is collected, not just the first: errors make the profile unusable
(`ProfileError` lists them all), warnings (unknown keys, thresholds a body cannot reach) are kept
on the `Profile`. Plain keys are checked from the schema's tables; written out here are the rules
that span keys: the layers and what names them, learned gestures, modes and repeat, unique names,
hotkeys, and the conflicts between rules. Values are only ever read as data: no string in a
profile is evaluated.

Entry points: `load_profile(path)` (read, parse, validate), `profile_from_text(text, source)`,
`validate_files(paths)` (what ``bodypad validate`` calls).
"""

from __future__ import annotations

import hashlib
import re
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

from bodypad.core.feature_catalog import EVENT, GESTURE_DISTANCE_SUFFIX
from bodypad.files.yaml import LoadedDocument, PathParts, path_text
from bodypad.rules import schema
from bodypad.rules.checks import Name, OneOf, Text
from bodypad.rules.errors import ProfileError, sort_issues
from bodypad.rules.loader import parse_yaml, read_text
from bodypad.rules.model import (
    Action,
    AnalogRule,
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
from bodypad.rules.validate.actions import analog_action, declared_layer, digital_action, on_output, output
from bodypad.rules.validate.conditions import Features, analog_input, condition
from bodypad.rules.validate.values import Invalid, Report, did_you_mean, found

_LAYER_NAME = Name("a layer name")
_GESTURE_NAME = Name("a gesture name")
_GESTURE_FILE = Text("the path of a gesture model file (.npz from `bodypad learn-gesture`)")
_MODE = OneOf(schema.MODES, f"one of {', '.join(schema.MODES)}")
#: A digital rule's own keys, after the ones every rule has.
_DIGITAL_ONLY = {name: key for name, key in schema.DIGITAL_RULE.items() if name not in schema.COMMON_RULE}
_NOT_A_PROFILE = f"expected a profile (a mapping with {schema.VERSION_KEY}: {schema.SCHEMA_VERSION} and rules), found"


class _ProfileChecker:
    """Checks one document and builds its `Profile`; every issue goes to `report`."""

    def __init__(self, doc: LoadedDocument, digest: str = "") -> None:
        self.doc = doc
        self.digest = digest
        self.report = Report(doc)
        self.features = Features()
        self.profile_output: str | None = None

    # ------------------------------------------------------------------ the document
    def profile(self) -> Profile:
        data, report = self.doc.data, self.report
        if data is None:
            raise ProfileError([report.issue((), f"{_NOT_A_PROFILE} an empty document")])
        if not isinstance(data, dict):
            raise ProfileError([report.issue((), f"{_NOT_A_PROFILE} {found(data)}")])
        report.check_keys(data, (), schema.TOP_LEVEL)
        version = report.optional(report.value, data, schema.TOP_LEVEL[schema.VERSION_KEY], ())
        top = report.plain(data, schema.TOP_LEVEL, ())
        layers = report.optional(self.layers, data) or (schema.DEFAULT_LAYER,)
        declared = "layers" in data
        self.profile_output = top["output"]
        if "gestures" in data:
            self.gestures(data["gestures"])
        rules = self.rules(data, layers, declared)
        hotkeys = self.hotkeys(data, layers, rules) if "hotkeys" in data else {}
        if report.errors:
            raise ProfileError(report.errors, report.warnings)
        return Profile(name=top["name"] or Path(self.doc.source).stem, rules=tuple(rules), layers=tuple(layers),
                       hotkeys=hotkeys, output=self.profile_output, description=top["description"] or "",
                       version=version or schema.SCHEMA_VERSION, source=self.doc.source, digest=self.digest,
                       warnings=sort_issues(report.warnings), gestures=dict(self.features.gesture_files))

    def layers(self, data: dict[Any, Any]) -> tuple[str, ...] | None:
        """The top-level ``layers`` list: unique layer names, the first active at start."""
        if "layers" not in data:
            return None
        value = data["layers"]
        if not isinstance(value, list) or not value:
            raise self.report.fail(("layers",), f"expected a list of layer names, found {found(value)}")
        names: list[str] = []
        for index, item in enumerate(value):
            path: PathParts = ("layers", index)
            try:
                layer = self.report.check(item, _LAYER_NAME, path)
            except Invalid:
                continue
            if layer in names:
                self.report.error(path, f"expected unique layer names, found {layer!r} again")
                continue
            names.append(layer)
        return tuple(names) or None

    def gestures(self, value: Any) -> None:
        """``gestures: {NAME: FILE}``: each file a gesture model holding NAME; declares NAME's features."""
        from bodypad.analysis.errors import AnalysisError
        from bodypad.learned.gestures import GestureModel

        report = self.report
        try:
            mapping = report.mapping(value, ("gestures",), "a mapping of gesture name to model file "
                                                          "(e.g. wave: gestures/wave.npz)")
        except Invalid:
            return
        source = Path(self.doc.source)
        base = source.parent if source.is_file() else Path.cwd()
        models: dict[Path, Any] = {}
        for raw_name, file in mapping.items():
            path: PathParts = ("gestures", str(raw_name))
            try:
                name = report.check(raw_name, _GESTURE_NAME, path)
                if "." in name or name.endswith(GESTURE_DISTANCE_SUFFIX):
                    raise report.fail(path, f"expected a gesture name without dots that does not end in "
                                            f"{GESTURE_DISTANCE_SUFFIX}, found {found(name)}")
                text = report.check(file, _GESTURE_FILE, path)
            except Invalid:
                continue
            file_path = (base / Path(text).expanduser()).resolve()
            if not file_path.is_file():
                report.error(path, f"expected a gesture model file (from `bodypad learn-gesture`), found "
                                   f"{found(text)}: no such file (relative paths start at {base})")
                continue
            if file_path not in models:
                try:
                    models[file_path] = GestureModel.load(file_path)
                except AnalysisError as exc:
                    models[file_path] = exc
            model = models[file_path]
            if isinstance(model, AnalysisError):
                report.error(path, f"expected a gesture model file, found {found(text)}: {model}")
                continue
            if name not in model.examples:
                report.error(path, f"expected a gesture that {text} holds ({', '.join(model.examples)}), found "
                                   f"{found(name)}{did_you_mean(name, model.examples)}")
                continue
            self.features.declare_gesture(name, str(file_path))

    # ------------------------------------------------------------------ rules
    def rules(self, data: dict[Any, Any], layers: Sequence[str], declared: bool) -> list[Rule]:
        """Every rule of the list, names unique, then the conflicts between them."""
        if "rules" not in data:
            self.report.missing((), schema.TOP_LEVEL["rules"])
            return []
        value = data["rules"]
        if not isinstance(value, list) or not value:
            self.report.error(("rules",), f"expected a list of rules, found {found(value)}")
            return []
        rules: list[Rule] = []
        first_seen: dict[str, int] = {}
        for index, item in enumerate(value):
            path: PathParts = ("rules", index)
            try:
                rule = self.rule(item, path, layers, declared)
            except Invalid:
                rule = None
            name = item.get("name") if isinstance(item, dict) else None
            if isinstance(name, str):
                if name in first_seen:
                    self.report.error((*path, "name"), f"expected a unique rule name, found {name!r} again "
                                                       f"(first at rules[{first_seen[name]}])")
                    continue
                first_seen[name] = index
            if rule is not None:
                rules.append(rule)
        self.conflicts(rules)
        return rules

    def rule(self, item: Any, path: PathParts, layers: Sequence[str], declared: bool) -> Rule:
        report = self.report
        rule = report.mapping(item, path, "a rule (a mapping with name, when or analog, and do)")
        name = report.value(rule, schema.COMMON_RULE["name"], path)
        if "when" in rule and "analog" in rule:
            raise report.fail(path, "expected either 'when' (a digital rule) or 'analog' (an analog rule), found both")
        if "when" not in rule and "analog" not in rule:
            raise report.fail(path, "expected either 'when' (a digital rule) or 'analog' (an analog rule), "
                                    "found neither")
        common = report.plain(rule, schema.COMMON_RULE, path)
        rule_layers = report.optional(self.rule_layers, rule, path, layers, declared)
        output = common["output"] if "output" in rule else self.profile_output
        description = common["description"] or ""
        if "when" in rule:
            analog_only = {k: "it belongs to analog rules (with 'analog')" for k in schema.ANALOG_RULE
                           if k not in schema.DIGITAL_RULE}
            analog_only.update({k: "it belongs inside 'analog' of an analog rule" for k in schema.ANALOG_INPUT
                                if k not in schema.DIGITAL_RULE})
            report.check_keys(rule, path, schema.DIGITAL_RULE, analog_only)
            return self.digital(rule, path, name, description, rule_layers, layers, output)
        digital_only = {k: "it applies to digital rules (with 'when') only" for k in schema.DIGITAL_RULE
                        if k not in schema.ANALOG_RULE}
        digital_only.update({k: "it belongs inside 'analog'" for k in schema.ANALOG_INPUT
                             if k not in schema.ANALOG_RULE})
        report.check_keys(rule, path, schema.ANALOG_RULE, digital_only)
        return self.analog(rule, path, name, description, rule_layers, output)

    def rule_layers(self, rule: dict[Any, Any], path: PathParts, layers: Sequence[str],
                    declared: bool) -> tuple[str, ...] | None:
        """A rule's ``layers``: one declared layer or a list of them; None (all layers) when absent."""
        if "layers" not in rule:
            return None
        value = rule["layers"]
        items = [value] if isinstance(value, str) else value
        if not isinstance(items, list) or not items:
            raise self.report.fail((*path, "layers"), f"expected a layer name or a list of them, found {found(value)}")
        out: list[str] = []
        for index, layer in enumerate(items):
            where: PathParts = (*path, "layers") if isinstance(value, str) else (*path, "layers", index)
            out.append(declared_layer(self.report, layer, where, layers, declared))
        return tuple(dict.fromkeys(out))

    # ------------------------------------------------------------------ digital rules
    def digital(self, rule: dict[Any, Any], path: PathParts, name: str, description: str,
                rule_layers: tuple[str, ...] | None, layers: Sequence[str], output: str | None) -> DigitalRule:
        report = self.report
        errors_before = len(report.errors)
        when = report.optional(condition, report, self.features, rule["when"], (*path, "when"))
        if "do" not in rule:
            report.missing(path, schema.DIGITAL_RULE["do"])
            action = None
        else:
            action = report.optional(digital_action, report, rule["do"], (*path, "do"), layers, schema.DIGITAL_ACTION)
            if isinstance(action, Output):
                kind = next(k for k in schema.OUTPUT_ACTIONS if k in rule["do"])
                on_output(report, output, action.device, action.target, (*path, "do", kind), rule)
            elif isinstance(action, Control):
                if "output" in rule:
                    report.warn((*path, "output"), f"ignored: a {action.command.replace('_', ' ')} action is done "
                                                   "by the engine, not sent to an output")
                output = None
        timing = report.plain(rule, _DIGITAL_ONLY, path)
        momentary = when is not None and is_momentary(when)
        mode = report.optional(self.mode, rule, path, when, action, momentary)
        if mode is not None and mode != "repeat":
            for key in ("repeat_s", "repeat_delay_s"):
                if key in rule:
                    report.error((*path, key), f"expected no {key} with mode {mode} (it applies to mode repeat), "
                                               f"found {found(rule[key])}")
        if mode == "repeat" and "repeat_s" not in rule:
            report.error(path, "expected a 'repeat_s' key (seconds between strokes) for mode repeat, found none")
        if momentary and timing["for_s"]:
            report.error((*path, "for_s"), f"expected 0 for a rule on an event (an instant cannot last), "
                                           f"found {found(rule['for_s'])}")
        if len(report.errors) > errors_before or when is None or action is None or mode is None:
            raise Invalid()
        return DigitalRule(name=name, when=when, action=action, mode=mode, for_s=timing["for_s"],
                           release_after_s=timing["release_after_s"], cooldown_s=timing["cooldown_s"],
                           cooldown_group=timing["cooldown_group"], repeat_s=timing["repeat_s"],
                           repeat_delay_s=timing["repeat_delay_s"], layers=rule_layers, output=output,
                           description=description, path=path_text(path))

    def mode(self, rule: dict[Any, Any], path: PathParts, when: Condition | None, action: Action | None,
             momentary: bool) -> str:
        """``mode``, default hold (tap on an event or for a control action); events and controls allow fewer."""
        if "mode" not in rule:
            return "tap" if momentary or isinstance(action, Control) else "hold"
        value = self.report.check(rule["mode"], _MODE, (*path, "mode"))
        if isinstance(action, Control) and value != "tap":
            raise self.report.fail((*path, "mode"), f"expected tap (or no mode) for a "
                                                    f"{action.command.replace('_', ' ')} action, which happens once "
                                                    f"per activation, found {value!r}")
        if momentary and value not in schema.EVENT_MODES:
            event = _first_event(when) if when is not None else "an event"
            raise self.report.fail((*path, "mode"), f"expected {' or '.join(schema.EVENT_MODES)} for a rule on the "
                                                    f"event {event} (an instant), found {value!r}")
        return value

    # ------------------------------------------------------------------ analog rules
    def analog(self, rule: dict[Any, Any], path: PathParts, name: str, description: str,
               rule_layers: tuple[str, ...] | None, output: str | None) -> AnalogRule:
        report = self.report
        where: PathParts = (*path, "analog")
        errors_before = len(report.errors)
        spec_in = report.optional(report.mapping, rule["analog"], where,
                                  "the analog input (a mapping with feature, gain, ...)")
        target = None
        if "do" not in rule:
            report.missing(path, schema.ANALOG_RULE["do"])
        else:
            target = report.optional(analog_action, report, rule["do"], (*path, "do"))
            if target is not None:
                kind = next(k for k in schema.ANALOG_ACTION if k in rule["do"])
                on_output(report, output, target[0], target[1], (*path, "do", kind), rule)
        if spec_in is None:
            raise Invalid()
        feature, curve, rate_limit = analog_input(report, self.features, spec_in, where, target)
        if len(report.errors) > errors_before or target is None:
            raise Invalid()
        return AnalogRule(name=name, feature=feature, curve=curve, device=target[0], target=target[1],
                          rate_limit=rate_limit, layers=rule_layers, output=output, description=description,
                          path=path_text(path))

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
                    self.report.error(_path_parts(rule.path, "output" if rule.output else "do"), (
                        f"expected {shown} sent to one output, found {_output_text(rule.output)} here and "
                        f"{_output_text(first.output)} in {first.path} ({first.name!r}): give them the same output"))
            if isinstance(rule, AnalogRule) and rule.device == "gamepad":
                for other in axes.get(rule.target, []):
                    if _share_layer(rule.layers, other.layers):
                        self.report.error(_path_parts(rule.path, "do", "gamepad_axis"), (
                            f"expected each gamepad axis driven by one rule per layer, found {rule.target!r} "
                            f"again (also {other.path}, {other.name!r}): give them different layers"))
                        break
                axes.setdefault(rule.target, []).append(rule)
            if isinstance(rule, DigitalRule) and isinstance(rule.action, Output):
                target, device = rule.action.target, rule.action.device
                seen = devices.get(target)
                if seen is not None and {seen[0], device} == {"keyboard", "gamepad"}:
                    self.report.error(_path_parts(rule.path, "do"), (
                        f"expected {target!r} on one device per profile, found it as a {device} target here and "
                        f"as a {seen[0]} target in {seen[1].path} ({seen[1].name!r}): split them into two profiles"))
                devices.setdefault(target, (device, rule))

    def hotkeys(self, data: dict[Any, Any], layers: Sequence[str], rules: list[Rule]) -> dict[str, Control]:
        """``hotkeys: {KEY: ACTION}``: control actions on keys that no rule sends."""
        report = self.report
        try:
            mapping = report.mapping(data["hotkeys"], ("hotkeys",),
                                     "a mapping of key name to action (e.g. f9: {pause: toggle})")
        except Invalid:
            return {}
        sent = {rule.action.target: rule for rule in rules
                if isinstance(rule, DigitalRule) and isinstance(rule.action, Output) and rule.device == "keyboard"}
        out: dict[str, Control] = {}
        for raw_key, action_value in mapping.items():
            path: PathParts = ("hotkeys", str(raw_key))
            try:
                key = output(report, "key", raw_key, path).target
                action = digital_action(report, action_value, path, layers, schema.HOTKEY_ACTION)
            except Invalid:
                continue
            assert isinstance(action, Control)
            if key in sent:
                report.error(path, f"expected a key the profile does not send, found {key!r}, which rule "
                                   f"{sent[key].name!r} presses: choose another key")
                continue
            if key in out:
                report.error(path, f"expected each hotkey once, found {key!r} again (another spelling of it)")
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


def _share_layer(a: tuple[str, ...] | None, b: tuple[str, ...] | None) -> bool:
    return a is None or b is None or bool(set(a) & set(b))


def _path_parts(rule_path: str, *more: str) -> PathParts:
    match = re.fullmatch(r"rules\[(\d+)\]", rule_path)
    return ("rules", int(match.group(1)), *more) if match else more


# ---------------------------------------------------------------------- entry points

def validate_document(doc: LoadedDocument, digest: str = "") -> Profile:
    """The `Profile` for a parsed document; `ProfileError` listing every error otherwise."""
    return _ProfileChecker(doc, digest).profile()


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
