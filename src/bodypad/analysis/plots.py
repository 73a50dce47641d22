"""Figures: joint coordinates over time (the paper's Fig. 10) and per-sensor raw signals.

matplotlib is imported only when a figure is drawn, with the non-interactive Agg backend (files
only, no display needed); without it, `MissingDependencyError` says how to install it.

- `plot_joints`: one row per joint, one column per world axis (x forward, y left, z up), the
  coordinate in metres over time in seconds, as the paper's Fig. 10 (§IV-B) shows chest, left wrist
  and right ankle; with a `Comparison` the aligned reference is drawn over bodypad's track.
- `plot_sensors`: for each sensor in a session, accelerometer (m/s²) and gyroscope (rad/s) per axis
  over host time, decoded from the recorded bytes (for troubleshooting a board or a mounting).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from bodypad.analysis.errors import AnalysisError, MissingDependencyError
from bodypad.analysis.track import PoseTrack, stack_joints

DEFAULT_JOINTS = ("chest", "left_wrist", "right_ankle")
AXES = ("x", "y", "z")


def _pyplot() -> Any:
    try:
        import matplotlib
    except ImportError as exc:
        raise MissingDependencyError("plots need matplotlib: pip install matplotlib "
                                     "(or the bodypad extra that includes it)") from exc
    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt

    return plt


def _save(fig: Any, path: str | Path, plt: Any) -> Path:
    p = Path(path)
    try:
        fig.savefig(p, dpi=110)
    except OSError as exc:
        raise AnalysisError(f"cannot write {p}: {exc.strerror} (choose a writable path)") from exc
    finally:
        plt.close(fig)
    return p


def plot_joints(track: PoseTrack, path: str | Path, joints: Sequence[str] = DEFAULT_JOINTS, *,
                comparison: Any | None = None, title: str | None = None) -> Path:
    """Write a PNG (or any format matplotlib knows by the suffix) of joint coordinates over time.

    `joints`: bodypad joint names; `comparison`: a `bodypad.analysis.compare.Comparison` whose aligned
    reference is overlaid (dashed) on its common time grid.
    """
    idx = stack_joints(joints)
    if not idx:
        raise AnalysisError("name at least one joint to plot (e.g. --joints chest,left_wrist)")
    plt = _pyplot()
    fig, axes = plt.subplots(len(idx), 3, figsize=(12, 2.4 * len(idx) + 0.6), sharex=True, squeeze=False)
    for row, (name, j) in enumerate(zip(joints, idx, strict=True)):
        for col, axis in enumerate(AXES):
            ax = axes[row][col]
            ax.plot(track.t_s, track.joint_m[:, j, col], lw=1.0, label="bodypad")
            if comparison is not None:
                ax.plot(comparison.t_s, comparison.reference_aligned_m[:, j, col], lw=1.0, ls="--",
                        label="reference")
            ax.set_ylabel(f"{name} {axis} (m)")
            ax.grid(True, alpha=0.3)
            if row == len(idx) - 1:
                ax.set_xlabel("time (s)")
    if comparison is not None:
        axes[0][0].legend(loc="best", fontsize="small")
    fig.suptitle(title or "joint coordinates over time (world: x forward, y left, z up)")
    fig.tight_layout()
    return _save(fig, path, plt)


def session_signals(path: str | Path) -> dict[int, dict[str, np.ndarray]]:
    """Per sensor id: ``t_s`` (N,) host seconds, ``acc_m_s2`` (N, 3), ``gyr_rad_s`` (N, 3), decoded from a
    session file with each sensor's HELLO ranges (samples before the first HELLO are skipped)."""
    from bodypad.files.session import read_session
    from bodypad.protocol import Framer, Hello, Sample
    from bodypad.protocol.scaling import Scale

    framer = Framer()
    scales: dict[int, Scale] = {}
    rows: dict[int, list[tuple[float, float, float, float, float, float, float]]] = {}
    for chunk in read_session(path).chunks():
        for packet in framer.feed(chunk.data):
            if isinstance(packet, Hello):
                scales[packet.sensor_id] = Scale.from_hello(packet)
            elif isinstance(packet, Sample) and packet.sensor_id in scales:
                s = scales[packet.sensor_id]
                ka, kg = s.acc_m_s2_per_count, s.gyr_rad_s_per_count
                a, g = packet.acc_raw, packet.gyr_raw
                rows.setdefault(packet.sensor_id, []).append(
                    (chunk.t_s, a[0] * ka, a[1] * ka, a[2] * ka, g[0] * kg, g[1] * kg, g[2] * kg))
    out = {}
    for sid, r in sorted(rows.items()):
        arr = np.array(r)
        out[sid] = {"t_s": arr[:, 0], "acc_m_s2": arr[:, 1:4], "gyr_rad_s": arr[:, 4:7]}
    return out


def plot_sensors(session_path: str | Path, path: str | Path, sensors: Sequence[int] | None = None) -> Path:
    """Write a figure of each sensor's raw accelerometer and gyroscope signals from a session file."""
    from bodypad.files.session import read_session

    signals = session_signals(session_path)
    names = read_session(session_path).sensor_names
    if sensors is not None:
        missing = [s for s in sensors if s not in signals]
        if missing:
            raise AnalysisError(f"no samples from sensor(s) {missing} in {session_path}; sensors present: "
                                f"{sorted(signals)}")
        signals = {s: signals[s] for s in sensors}
    if not signals:
        raise AnalysisError(f"{session_path}: no decodable samples (was anything recorded?)")
    plt = _pyplot()
    fig, axes = plt.subplots(len(signals), 2, figsize=(12, 2.2 * len(signals) + 0.6), sharex=True, squeeze=False)
    for row, (sid, sig) in enumerate(signals.items()):
        label = f"{sid} {names.get(sid, '')}".strip()
        for col, (key, unit) in enumerate((("acc_m_s2", "m/s²"), ("gyr_rad_s", "rad/s"))):
            ax = axes[row][col]
            for k, axis in enumerate(AXES):
                ax.plot(sig["t_s"], sig[key][:, k], lw=0.8, label=axis)
            ax.set_ylabel(f"{label}\n{key.split('_')[0]} ({unit})")
            ax.grid(True, alpha=0.3)
    axes[0][0].legend(loc="upper right", fontsize="small", ncol=3)
    for ax in axes[-1]:
        ax.set_xlabel("time (s)")
    fig.suptitle(f"raw sensor signals: {Path(session_path).name}")
    fig.tight_layout()
    return _save(fig, path, plt)
