"""Reading the analysis models' ``.npz`` files (correction, gestures): arrays and JSON metadata, never pickles.

`read_npz(path, what, fix)` returns every array of the file as a plain dict, or raises
`CorrectionModelError`-style one-line errors (the class is the caller's) for a missing, unreadable,
truncated or foreign file, naming the file, what it should be, and how to get one.
"""

from __future__ import annotations

import json
import zipfile
from pathlib import Path
from typing import Any

import numpy as np


def read_npz(path: str | Path, what: str, fix: str,
             error: type[Exception]) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
    """(arrays, metadata) of the ``.npz`` at `path`; the JSON ``meta`` array is decoded, not returned as an array.

    `what` names the file's kind ("a bodypad correction model"), `fix` says how to make one; errors
    are raised as `error(message)`.
    """
    p = Path(path)
    if not p.is_file():
        raise error(f"{p}: no such file ({what} expected; check the path, or {fix})")
    try:
        with np.load(p, allow_pickle=False) as data:
            arrays = {k: np.array(data[k]) for k in data.files}
        meta = json.loads(str(arrays.pop("meta")))
    except OSError as exc:
        raise error(f"cannot read {p}: {exc.strerror or exc} (check the file's permissions)") from None
    except (KeyError, ValueError, zipfile.BadZipFile, EOFError) as exc:
        reason = "no metadata" if isinstance(exc, KeyError) else "not a readable .npz, or truncated"
        raise error(f"{p}: not {what} ({reason}); {fix}") from None
    if not isinstance(meta, dict):
        raise error(f"{p}: not {what} (bad metadata); {fix}")
    return arrays, meta
