"""Pipeline stages: thin adapters that run the pure `core` algorithms on the pipeline's values.

Each stage has a `name`, `process(value) -> value | None`, `close()` and `status()`; the pipeline
(`bodypad.pipeline`) is the only module that chains them.
"""
