"""Scenarios: timed sequences of actions that blend into each other, written in YAML.

A scenario file (loaded with the YAML safe loader, nothing evaluated; `bodypad.files.yaml`)::

    name: fps-demo                 # optional, defaults to the file name
    description: what it shows     # optional
    body: {height_m: 1.75}         # optional, any bodypad.core.skeleton.BodyDimensions field (metres)
    sway: 1.0                      # optional, scales the natural standing sway (0 = none)
    prelude: calibration           # optional: a built-in scenario whose steps play first (its last,
                                   # endless step left out), e.g. the calibration routine
    steps:
      - {action: idle, duration_s: 2}
      - {action: lean, direction: left, angle_deg: 20, duration_s: 2, blend_s: 0.5}
      - {action: walk, cadence_spm: 110, duration_s: .inf}

Each step runs for ``duration_s`` seconds (only the last may be ``.inf``: it then goes on for ever)
and blends in from the previous step over its first ``blend_s`` seconds (default 0.5; C2 smooth
cross-fade of the two actions' DOFs). The remaining keys are the action's parameters (see
`bodypad.sim.actions.ACTIONS`; ``bodypad.sim.scenario.describe_actions()`` lists them). After its
last step a finite scenario holds that step's pose (a finite walk has come to a stop by then).

Errors are `ScenarioError`, one line naming the file, the line and the path inside it
(``steps[2].angle_deg``), what was expected and what was found.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from importlib import resources
from pathlib import Path
from typing import Any, TypeGuard

import numpy as np
from numpy.typing import NDArray
from scipy.integrate import cumulative_trapezoid
from scipy.interpolate import CubicSpline

from bodypad.core.skeleton import BodyDimensions, Skeleton
from bodypad.files.yaml import LineIndex, LoadedDocument, YamlFileError, load_document, parse_yaml
from bodypad.sim.actions import ACTIONS, Action, BodySway, StepContext, _Walking
from bodypad.sim.curves import ramp
from bodypad.sim.errors import ScenarioError
from bodypad.sim.motion import Event, Pose
from bodypad.sim.posing import SIDES, build_pose

Array = NDArray[np.float64]

DEFAULT_BLEND_S = 0.5
#: Grid step for integrating the body's travel over the floor, seconds.
TRAVEL_STEP_S = 1e-3
_TOP_KEYS = ("name", "description", "body", "sway", "prelude", "steps")
_STEP_KEYS = ("action", "duration_s", "blend_s")


@dataclass(frozen=True)
class StepSpec:
    """One validated step: the action's name, duration, blend-in and parameters."""

    action: str
    duration_s: float
    blend_s: float
    params: dict[str, Any]
    path: str
    #: ``"file:line"`` of the step, for messages (a prelude's steps name the prelude).
    where: str = ""


@dataclass(frozen=True)
class ScenarioSpec:
    """A validated scenario file."""

    name: str
    description: str
    body: BodyDimensions
    sway: float
    steps: tuple[StepSpec, ...]
    source: str

    @property
    def scripted_s(self) -> float:
        """Length of the finite steps, s (an endless last step not counted): when the script is over."""
        return float(sum(s.duration_s for s in self.steps if math.isfinite(s.duration_s)))


def builtin_names() -> list[str]:
    """Names of the scenarios shipped in `bodypad/sim/scenarios/`."""
    folder = resources.files("bodypad.sim") / "scenarios"
    return sorted(p.name[:-5] for p in folder.iterdir() if p.name.endswith(".yaml"))


def describe_actions() -> str:
    """A readable list of the built-in actions and their parameters."""
    lines = []
    for name, cls in ACTIONS.items():
        params = ", ".join(f"{p}={spec.default!r} ({spec.help})" for p, spec in cls.PARAMS.items())
        lines.append(f"{name}: {cls.summary}" + (f"; {params}" if params else ""))
    return "\n".join(lines)


def read_scenario(name_or_path: str | Path) -> ScenarioSpec:
    """A built-in scenario by name, or a YAML file by path, validated."""
    text_name = str(name_or_path)
    try:
        if text_name in builtin_names():
            text = (resources.files("bodypad.sim") / "scenarios" / f"{text_name}.yaml").read_text(encoding="utf-8")
            doc = parse_yaml(text, f"{text_name} (built-in scenario)", "scenario")
            default_name = text_name
        else:
            doc = load_document(name_or_path, "scenario", missing_fix="give an existing YAML file or a built-in "
                                                                      f"name ({', '.join(builtin_names())})")
            default_name = Path(name_or_path).stem
    except YamlFileError as exc:
        raise ScenarioError(str(exc)) from None
    return parse_scenario(doc.data, doc.source, default_name, doc.lines)


def _fail(doc: LoadedDocument, path: str, expected: str, found: Any) -> ScenarioError:
    return ScenarioError(f"{doc.where(path)}: {path}: expected {expected}, found {found!r}")


def _number(value: Any) -> TypeGuard[float]:
    return isinstance(value, int | float) and not isinstance(value, bool)


def parse_scenario(data: Any, source: str, default_name: str = "scenario", lines: LineIndex | None = None
                   ) -> ScenarioSpec:
    """Validate loaded YAML data into a `ScenarioSpec`; `source` names the file in errors, `lines` their lines."""
    doc = LoadedDocument(data, lines or LineIndex(), source)
    if not isinstance(data, dict):
        raise _fail(doc, "(top level)", "a mapping with a 'steps' list", type(data).__name__)
    for key in data:
        if key not in _TOP_KEYS:
            raise _fail(doc, str(key), f"one of the keys {', '.join(_TOP_KEYS)}", key)
    name = data.get("name", default_name)
    if not isinstance(name, str) or not name:
        raise _fail(doc, "name", "a non-empty string", name)
    description = data.get("description", "")
    if not isinstance(description, str):
        raise _fail(doc, "description", "a string", description)
    body_data = data.get("body", {}) or {}
    if not isinstance(body_data, dict):
        raise _fail(doc, "body", "a mapping of body lengths in metres", body_data)
    known_body = [f.name for f in fields(BodyDimensions)]
    for key, value in body_data.items():
        if key not in known_body:
            raise _fail(doc, f"body.{key}", f"one of {', '.join(known_body)}", key)
        if not _number(value) or not 0.3 < value < 3.0:
            raise _fail(doc, f"body.{key}", "a length in metres between 0.3 and 3", value)
    body = BodyDimensions(**body_data)
    sway = data.get("sway", 1.0)
    if not _number(sway) or not 0 <= sway <= 5:
        raise _fail(doc, "sway", "a number from 0 to 5", sway)
    steps_data = data.get("steps")
    if not isinstance(steps_data, list) or not steps_data:
        raise _fail(doc, "steps", "a non-empty list of steps", steps_data)
    steps = []
    prelude = data.get("prelude")
    if prelude is not None:
        if prelude not in builtin_names() or prelude == default_name:
            raise _fail(doc, "prelude", f"the name of another built-in scenario ({', '.join(builtin_names())})",
                        prelude)
        steps += [s for s in read_scenario(prelude).steps if s.duration_s != math.inf]
    for i, step in enumerate(steps_data):
        steps.append(_parse_step(step, doc, f"steps[{i}]", last=i == len(steps_data) - 1))
    return ScenarioSpec(name, description, body, float(sway), tuple(steps), source)


def _parse_step(step: Any, doc: LoadedDocument, path: str, last: bool) -> StepSpec:
    if not isinstance(step, dict):
        raise _fail(doc, path, "a mapping with 'action' and 'duration_s'", step)
    action = step.get("action")
    if not isinstance(action, str) or action not in ACTIONS:
        raise _fail(doc, f"{path}.action", f"one of {', '.join(ACTIONS)}", action)
    cls = ACTIONS[action]
    raw_duration = step.get("duration_s")
    duration = float(raw_duration) if _number(raw_duration) else math.nan
    if not duration > 0:  # also refuses NaN and anything not a number
        raise _fail(doc, f"{path}.duration_s", "a duration in seconds > 0 (or .inf on the last step)",
                    raw_duration)
    if math.isinf(duration) and (not last or action == "turn"):
        raise _fail(doc, f"{path}.duration_s", "a finite duration (only the last step may be .inf, and not a "
                    "turn)", duration)
    blend = step.get("blend_s", DEFAULT_BLEND_S)
    if not _number(blend) or not 0 <= blend <= 10:
        raise _fail(doc, f"{path}.blend_s", "a blend time in seconds from 0 to 10", blend)
    params = {}
    for key, value in step.items():
        if key in _STEP_KEYS:
            continue
        spec = cls.PARAMS.get(key)
        if spec is None:
            allowed = ", ".join((*_STEP_KEYS, *cls.PARAMS))
            raise _fail(doc, f"{path}.{key}", f"a parameter of {action} ({allowed})", key)
        if spec.choices:
            if value not in spec.choices:
                raise _fail(doc, f"{path}.{key}", spec.describe(), value)
        elif not (_number(value) and math.isfinite(value) and spec.low is not None and spec.high is not None
                  and spec.low <= value <= spec.high):
            raise _fail(doc, f"{path}.{key}", f"{spec.describe()} ({spec.help})", value)
        params[key] = float(value) if _number(value) else value
    return StepSpec(action, float(duration), float(blend), params, path, doc.where(f"{path}.duration_s"))


class ScenarioMotion:
    """A scenario as a `Motion`: poses, ground-truth events and heel strikes for any time."""

    def __init__(self, spec: ScenarioSpec, seed: int = 0, height_m: float | None = None) -> None:
        body = spec.body if height_m is None else BodyDimensions(**{**_fields(spec.body), "height_m": height_m})
        self.spec = spec
        self.name = spec.name
        self.skeleton = Skeleton(body)
        self._sway = BodySway(self.skeleton, seed, spec.sway)
        starts = np.concatenate([[0.0], np.cumsum([s.duration_s for s in spec.steps])[:-1]])
        self._starts = starts
        self._blends = [0.0] + [s.blend_s for s in spec.steps[1:]]
        self.actions: list[Action] = []
        for i, step in enumerate(spec.steps):
            blend_out = self._blends[i + 1] if i + 1 < len(spec.steps) else 0.0
            ctx = StepContext(self.skeleton, float(starts[i]), step.duration_s, self._blends[i], blend_out, self._sway)
            action = ACTIONS[step.action](ctx, step.params)
            need = action.min_duration_s()
            if step.duration_s + 1e-9 < need:
                raise ScenarioError(f"{step.where or spec.source}: {step.path}.duration_s: {step.action} needs at "
                                    f"least {need:.2f} s here (its blend-in included), found {step.duration_s:g}; "
                                    "make the step longer or the blend shorter")
            self.actions.append(action)
        last = len(spec.steps) - 1
        self.duration_s = float(starts[last] + spec.steps[last].duration_s)
        self._travel = _Travel(self) if any(isinstance(a, _Walking) for a in self.actions) else None
        self.events, self.heel_strikes_s = self._ground_truth()

    # --- blending -------------------------------------------------------------------------

    def _window(self, i: int) -> tuple[float, float]:
        lo = -math.inf if i == 0 else float(self._starts[i])
        hi = math.inf if i + 1 >= len(self.actions) else float(self._starts[i + 1] + self._blends[i + 1])
        return lo, hi

    def weight(self, i: int, t_s: Array) -> Array:
        """Blend weight of step `i` at times `t_s`: rises over its blend-in, falls over the next one's."""
        t = np.asarray(t_s, dtype=np.float64)
        rise = np.ones_like(t) if i == 0 else ramp(t, float(self._starts[i]), self._blends[i])
        if i + 1 < len(self.actions):
            rise = rise * (1.0 - ramp(t, float(self._starts[i + 1]), self._blends[i + 1]))
        return rise

    def _active(self, t: Array):
        lo_t, hi_t = float(t.min()), float(t.max())
        for i in range(len(self.actions)):
            lo, hi = self._window(i)
            if hi >= lo_t and lo <= hi_t:
                mask = (t >= lo) & (t <= hi)
                if mask.any():
                    yield i, mask

    def dofs(self, t_s: Array) -> dict[str, Array]:
        """Blended DOFs at times `t_s` (N,)."""
        t = np.asarray(t_s, dtype=np.float64)
        total: dict[str, Array] = {}
        for i, mask in self._active(t):
            w = self.weight(i, t[mask])
            for name, value in self.actions[i].dofs(t[mask] - self._starts[i]).items():
                acc = total.setdefault(name, np.zeros(len(t)))
                acc[mask] += w * np.broadcast_to(value, w.shape)
        return total

    def velocity(self, t_s: Array) -> tuple[Array, Array]:
        """Blended forward speed (m/s) and turning rate (rad/s) over the floor at times `t_s`."""
        t = np.asarray(t_s, dtype=np.float64)
        speed, yaw = np.zeros(len(t)), np.zeros(len(t))
        for i, mask in self._active(t):
            w = self.weight(i, t[mask])
            v, r = self.actions[i].velocity(t[mask] - self._starts[i])
            speed[mask] += w * v
            yaw[mask] += w * r
        return speed, yaw

    def pose(self, t_s: Array) -> Pose:
        t = np.asarray(t_s, dtype=np.float64)
        if self._travel is None:
            xy, heading = np.zeros((len(t), 2)), np.zeros(len(t))
        else:
            xy, heading = self._travel(t)
        return build_pose(self.skeleton, self.dofs(t), xy, heading)

    # --- ground truth ---------------------------------------------------------------------

    def _ground_truth(self) -> tuple[list[Event], dict[str, Array]]:
        events: list[Event] = []
        strikes: dict[str, list[float]] = {side: [] for side in SIDES}
        for i, action in enumerate(self.actions):
            events.extend(action.events())
            for side, times in action.heel_strikes().items():
                kept = times[self.weight(i, times) >= 0.5] if len(times) else times
                strikes[side].extend(float(x) for x in kept)
        heel = {side: np.array(sorted(times)) for side, times in strikes.items()}
        events.extend(Event("heel_strike", t, t, t, side) for side in SIDES for t in heel[side])
        events.sort(key=lambda e: (e.t_start_s, e.kind))
        return events, heel


def _fields(body: BodyDimensions) -> dict[str, Any]:
    return {f.name: getattr(body, f.name) for f in fields(body)}


class _Travel:
    """The body's root point and heading over time, integrated from the blended walking velocities."""

    def __init__(self, motion: ScenarioMotion) -> None:
        last = len(motion.actions) - 1
        self.t_end = float(motion._starts[last] + motion._blends[last]) + 3.0
        if math.isfinite(motion.duration_s):
            self.t_end = max(self.t_end, motion.duration_s + 3.0)
        grid = np.arange(0.0, self.t_end + TRAVEL_STEP_S, TRAVEL_STEP_S)
        for i, action in enumerate(motion.actions):
            if action.target_turn_rad is not None:
                lo, hi = motion._window(i)
                t = grid[(grid >= lo) & (grid <= hi)]
                achieved = np.trapezoid(motion.weight(i, t) * action.velocity(t - motion._starts[i])[1], t)
                if abs(achieved) > 1e-9:
                    action.yaw_scale *= action.target_turn_rad / achieved
        speed, yaw = motion.velocity(grid)
        heading = cumulative_trapezoid(yaw, grid, initial=0.0)
        x = cumulative_trapezoid(speed * np.cos(heading), grid, initial=0.0)
        y = cumulative_trapezoid(speed * np.sin(heading), grid, initial=0.0)
        self._spline = CubicSpline(grid, np.column_stack([x, y, heading]))
        self._end_state = (float(x[-1]), float(y[-1]), float(heading[-1]))
        self._steady = motion.actions[last].steady_velocity()

    def __call__(self, t: Array) -> tuple[Array, Array]:
        out = self._spline(np.clip(t, 0.0, self.t_end))
        after = t > self.t_end
        if after.any():
            x0, y0, h0 = self._end_state
            v, r = self._steady
            dt = t[after] - self.t_end
            heading = h0 + r * dt
            if abs(r) > 1e-9:
                x = x0 + v / r * (np.sin(heading) - np.sin(h0))
                y = y0 - v / r * (np.cos(heading) - np.cos(h0))
            else:
                x, y = x0 + v * dt * np.cos(h0), y0 + v * dt * np.sin(h0)
            out[after] = np.column_stack([x, y, heading])
        return out[:, :2], out[:, 2]


def load_scenario(name_or_path: str | Path, seed: int = 0, height_m: float | None = None) -> ScenarioMotion:
    """Read, validate and build a scenario (built-in name or YAML path) as a `Motion`."""
    return ScenarioMotion(read_scenario(name_or_path), seed=seed, height_m=height_m)
