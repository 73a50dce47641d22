"""Where the shipped profiles (fps, flight, powerpoint) are: `profiles/` beside the package source.

`shipped_profile("fps")` returns the path of ``fps.yaml``, looking first inside the installed
package (``bodypad/profiles/``, when the profiles are installed as package data) and then in the
source checkout's ``profiles/`` folder (an editable install).
"""

from __future__ import annotations

from importlib import resources
from pathlib import Path

from bodypad.errors import UsageError

#: The profiles that come with bodypad, after the paper's §IV-C.
SHIPPED = ("fps", "flight", "powerpoint")


def _folders() -> list[Path]:
    folders: list[Path] = []
    try:
        packaged = resources.files("bodypad") / "profiles"
        if packaged.is_dir():
            folders.append(Path(str(packaged)))
    except (ModuleNotFoundError, TypeError):
        pass
    checkout = Path(__file__).resolve().parents[3] / "profiles"
    if checkout.is_dir():
        folders.append(checkout)
    return folders


def shipped_profile(name: str) -> Path:
    """The path of a shipped profile by name (``fps``, ``flight``, ``powerpoint``); `UsageError` if absent."""
    stem = name.removesuffix(".yaml")
    for folder in _folders():
        path = folder / f"{stem}.yaml"
        if path.is_file():
            return path
    known = ", ".join(SHIPPED)
    raise UsageError(f"no shipped profile called {name!r} (shipped: {known}); give a path to a .yaml file instead")
