"""Figures are written as real, non-empty PNGs (decoded and inspected, not just stat'ed)."""

from __future__ import annotations

import numpy as np
import pytest

from bodypad.analysis.compare import Reference, compare
from bodypad.analysis.errors import AnalysisError
from bodypad.files.session import SessionWriter
from bodypad.pipeline import Pipeline
from bodypad.transports import open_source

pytest.importorskip("matplotlib")


def _image(path):
    import matplotlib.image as mpimg

    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    return mpimg.imread(path)


def _drawn_fraction(img) -> float:
    """Fraction of pixels that are not (near) white: lines, text and axes."""
    return float(np.mean(img[..., :3].min(axis=-1) < 0.8))


@pytest.fixture(scope="module")
def session(tmp_path_factory):
    path = tmp_path_factory.mktemp("plots") / "fps.bpr"
    url = "sim://fps-demo?speed=max&duration_s=2&sensors=3"
    writer = SessionWriter(path, {"sensor_names": {"0": "chest", "1": "head", "2": "left_upper_arm"}}, source_url=url)
    Pipeline(open_source(url), [], recorder=writer).run()
    return path


def test_joint_plot_is_a_non_empty_png(tmp_path, fps_track):
    from bodypad.analysis.plots import plot_joints

    out = plot_joints(fps_track, tmp_path / "fig10.png", ["chest", "left_wrist", "right_ankle"])
    img = _image(out)
    assert img.shape[0] > 300 and img.shape[1] > 800
    assert 0.01 < _drawn_fraction(img) < 0.5


def test_joint_plot_with_reference_overlay(tmp_path, fps_track):
    from bodypad.analysis.plots import plot_joints

    result = compare(fps_track, Reference.from_track(fps_track), max_lag_s=0.2)
    img = _image(plot_joints(fps_track, tmp_path / "cmp.png", ["left_wrist"], comparison=result))
    assert _drawn_fraction(img) > 0.01


def test_unknown_joint_is_a_user_error(tmp_path, fps_track):
    from bodypad.analysis.plots import plot_joints

    with pytest.raises(AnalysisError, match="unknown joint 'nose'"):
        plot_joints(fps_track, tmp_path / "x.png", ["nose"])


def test_sensor_plot_from_a_session(tmp_path, session):
    from bodypad.analysis.plots import plot_sensors, session_signals

    signals = session_signals(session)
    assert sorted(signals) == [0, 1, 2]
    acc = signals[0]["acc_m_s2"]
    assert acc.shape[0] > 300 and 8.0 < np.median(np.linalg.norm(acc, axis=1)) < 11.5  # gravity, m/s²
    img = _image(plot_sensors(session, tmp_path / "raw.png"))
    assert _drawn_fraction(img) > 0.01
    with pytest.raises(AnalysisError, match="sensors present"):
        plot_sensors(session, tmp_path / "y.png", sensors=[7])
