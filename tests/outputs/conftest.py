"""Fixtures for the output tests: a real X server (Xvfb), a real X client watching it, a calibration, a scenario."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from tests.support.x11 import SIM_RATE, XObserver, Xvfb

WALK_EARLY = """name: walk-early
description: stand one second, then march on the spot (no calibration prelude, so use a saved calibration)
steps:
  - {action: idle, duration_s: 1}
  - {action: walk_in_place, cadence_spm: 110, duration_s: .inf}
"""


@pytest.fixture(scope="session")
def x_display():
    """DISPLAY of a private Xvfb, set in this process's environment for the session (pynput reads it)."""
    try:
        server = Xvfb()
    except FileNotFoundError:
        pytest.skip("Xvfb is not installed (apt-get install -y --no-install-recommends xvfb xauth): "
                    "the keyboard/mouse tests need a real X server")
    previous = os.environ.get("DISPLAY")
    os.environ["DISPLAY"] = server.display
    try:
        yield server.display
    finally:
        if previous is None:
            os.environ.pop("DISPLAY", None)
        else:
            os.environ["DISPLAY"] = previous
        server.close()


@pytest.fixture
def x_observer(x_display):
    """A fresh X client with a focused full-screen window; the pointer starts at x11.POINTER_START."""
    observer = XObserver(x_display)
    try:
        yield observer
    finally:
        observer.close()


@pytest.fixture
def pynput_output(x_display):
    """A pynput backend on the test X server (an OutputStage closes its backend, so one per test)."""
    from bodypad.outputs import create_backend

    backend = create_backend("pynput")
    yield backend
    backend.close()


@pytest.fixture(scope="session")
def fps_calibration(tmp_path_factory):
    """A calibration file of the simulated body, made by the real command (`bodypad calibrate sim://calibration`).

    The same body (seed 0, random mounting) as any sim:// run, so runs of scenarios without the
    calibration prelude use it with ``--calibration`` and act from their first steps.
    """
    import subprocess
    import sys

    path = tmp_path_factory.mktemp("calibration") / "calibration.json"
    done = subprocess.run([sys.executable, "-m", "bodypad", "calibrate", f"sim://calibration?speed=max&{SIM_RATE}",
                           "-o", str(path)], capture_output=True, text=True, timeout=300)
    assert done.returncode == 0 and path.exists(), done.stdout + done.stderr
    return path


@pytest.fixture(scope="module")
def walk_early(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("scenario") / "walk-early.yaml"
    path.write_text(WALK_EARLY)
    return path
