"""`record`: keeps every device call in memory, for tests and for checking a profile's output.

`calls` holds what a device would have received, in order: ``("press", "w")``,
``("release", "w")``, ``("move", 1, 0)`` (whole pixels, after sub-pixel accumulation),
``("axis", "left_x", 0.5)``, ``("hat", "dpad", 0, 1)``. A tap is a press then a release.
`syncs` counts `sync()` calls that had something to deliver.
"""

from __future__ import annotations

from typing import Any

from bodypad.outputs._base import OutputBackend
from bodypad.outputs.targets import ANY_TARGET, TargetSet


class RecordBackend(OutputBackend):
    """Records calls instead of sending them; accepts any target a real backend would."""

    name = "record"
    targets = ANY_TARGET

    def __init__(self, targets: TargetSet | None = None) -> None:
        super().__init__()
        if targets is not None:  # mirror a real backend's names, e.g. GAMEPAD_TARGETS
            self.targets = targets  # type: ignore[misc]
        self.calls: list[tuple[Any, ...]] = []
        self.syncs = 0
        self._pending = False

    def _add(self, call: tuple[Any, ...]) -> None:
        self.calls.append(call)
        self._pending = True

    def _press(self, target: str) -> None:
        self._add(("press", target))

    def _release(self, target: str) -> None:
        self._add(("release", target))

    def _move(self, dx_px: int, dy_px: int) -> None:
        self._add(("move", dx_px, dy_px))

    def _set_axis(self, target: str, value: float) -> None:
        self._add(("axis", target, value))

    def _set_hat(self, target: str, x: int, y: int) -> None:
        self._add(("hat", target, x, y))

    def _sync(self) -> None:
        if self._pending:
            self.syncs += 1
            self._pending = False

    def clear(self) -> None:
        """Forget the calls recorded so far (what is held stays held)."""
        with self._lock:
            self.calls.clear()
