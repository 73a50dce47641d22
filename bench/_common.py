"""Shared helpers for benchmarks: data location, timing, table and JSON output."""

from __future__ import annotations

import json
import os
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

CHECKOUT = Path(__file__).resolve().parents[1]


def data_dir() -> Path:
    """Where the real datasets are: $BODYPAD_DATA, default ../shared/datasets beside the checkout."""
    return Path(os.environ.get("BODYPAD_DATA", CHECKOUT.parent / "shared" / "datasets"))


def best_of(repeats: int, run: Callable[[], Any]) -> float:
    """Shortest wall time of `repeats` runs of `run()`, seconds (the least disturbed run)."""
    best = float("inf")
    for _ in range(repeats):
        start = time.perf_counter()
        run()
        best = min(best, time.perf_counter() - start)
    return best


def print_table(headers: list[str], rows: list[list[Any]]) -> None:
    cells = [headers] + [[f"{c:,.0f}" if isinstance(c, float) and abs(c) >= 100 else
                          f"{c:.3g}" if isinstance(c, float) else str(c) for c in row] for row in rows]
    widths = [max(len(r[i]) for r in cells) for i in range(len(headers))]
    for n, row in enumerate(cells):
        print("  ".join(c.rjust(w) if i else c.ljust(w) for i, (c, w) in enumerate(zip(row, widths, strict=True))))
        if n == 0:
            print("  ".join("-" * w for w in widths))


def emit_json(obj: dict[str, Any]) -> None:
    """The machine-readable result: one JSON object on the last line of output."""
    print(json.dumps(obj, sort_keys=True))
