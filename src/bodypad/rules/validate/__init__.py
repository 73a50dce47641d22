"""Checking a parsed profile against the schema (`bodypad.rules.schema`) and building a `Profile`.

- `values`: the report every issue goes to, how values read in messages, and the walk over a schema
  table's checked keys (`Key.check`, `Key.default`);
- `conditions`: feature names, `when` conditions and an analog rule's input curve;
- `actions`: what a rule or hotkey does (`do`), and whether its output has the target;
- `profile`: the whole document, each rule, and what spans keys and rules (layers, gestures, modes,
  repeat, unique names, hotkeys, conflicts); the entry points below.

Entry points: `load_profile(path)` (read, parse, validate), `profile_from_text(text, source)`,
`validate_document(doc)`, `validate_files(paths)` (what ``bodypad validate`` calls).
"""

from bodypad.rules.validate.profile import load_profile, profile_from_text, validate_document, validate_files

__all__ = ["load_profile", "profile_from_text", "validate_document", "validate_files"]
