"""Profiles and the rule engine: YAML profile -> validated `Profile` -> `Engine` -> input events.

- `load_profile(path)` / `profile_from_text(text)`: read (YAML safe loader), validate against the
  schema (`bodypad.rules.schema`, version 1), raise `ProfileError` naming file, line, path inside
  the file, what was expected and what was found;
- `validate_files(paths) -> (ok, lines)`: what ``bodypad validate`` prints;
- `Engine(profile).update(frame, t_s) -> [InputEvent]`: one tick; `state()` for the viewer;
- `LiveEngine(path)` / `ProfileWatcher(path)`: hot reload that keeps the last good version;
- `Feature` / `FeatureFrame` / `make_frame`: what the features stage hands the engine;
- `RulesStage`: the engine as a pipeline stage (`bodypad.pipeline.FeatureTick` in);
  `shipped_profile(name)` finds the shipped fps/flight/powerpoint profiles.

The profile format is documented with examples in docs/profiles.md.
"""

from bodypad.rules.engine import Engine
from bodypad.rules.errors import ProfileError, ProfileIssue
from bodypad.rules.frame import Feature, FeatureFrame, make_frame
from bodypad.rules.handlers import AxisHandler, DigitalHandler, MouseHandler, compile_rule
from bodypad.rules.model import Profile
from bodypad.rules.shipped import SHIPPED, shipped_profile
from bodypad.rules.stage import RulesStage
from bodypad.rules.validate import load_profile, profile_from_text, validate_files
from bodypad.rules.watcher import LiveEngine, ProfileWatcher, Reload

__all__ = ["SHIPPED", "AxisHandler", "DigitalHandler", "Engine", "Feature", "FeatureFrame",
           "LiveEngine", "MouseHandler", "Profile", "ProfileError", "ProfileIssue", "ProfileWatcher", "Reload",
           "RulesStage", "compile_rule", "load_profile", "make_frame", "profile_from_text", "shipped_profile",
           "validate_files"]
