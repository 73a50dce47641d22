"""bench/fusion_broad.py runs on any BROAD-style folder: here a tiny synthetic one (no dataset needed)."""

from __future__ import annotations

import importlib.util
import json
import sys
from pathlib import Path

import numpy as np
import pytest

from tests.support.signals import synth, wobble

BENCH = Path(__file__).resolve().parents[2] / "bench" / "fusion_broad.py"


def load_bench():
    spec = importlib.util.spec_from_file_location("fusion_broad", BENCH)
    mod = importlib.util.module_from_spec(spec)
    sys.modules["fusion_broad"] = mod  # dataclasses look their module up
    spec.loader.exec_module(mod)  # type: ignore[union-attr]
    return mod


def write_trial(path: Path, seed: int) -> None:
    h5py = pytest.importorskip("h5py")
    rate = 100.0
    t, acc, gyr, mag, truth = synth(lambda tk: np.zeros(3) if tk < 3 else 0.4 * wobble(tk), 8.0,
                                    rate=rate, gyr_noise=0.003, acc_noise=0.05, seed=seed)
    truth = truth.copy()
    truth[:5] = np.nan  # markers not visible
    with h5py.File(path, "w") as f:
        f.attrs["sampling_rate"] = rate
        f["imu_acc"] = acc
        f["imu_gyr"] = gyr
        f["imu_mag"] = mag
        f["opt_quat"] = truth
        f["movement"] = t >= 3.0


def test_bench_json_shape_on_a_broad_style_folder(tmp_path, capsys):
    pytest.importorskip("h5py")
    write_trial(tmp_path / "01_undisturbed_a.hdf5", 1)
    write_trial(tmp_path / "02_disturbed_b.hdf5", 2)
    (tmp_path / "trials.json").write_text(json.dumps({
        "groups": [{"name": "undisturbed"}, {"name": "disturbed"}],
        "trials": {"01_undisturbed_a": {"groups": ["all_trials", "undisturbed"]},
                   "02_disturbed_b": {"groups": ["all_trials", "disturbed"]}},
    }))
    bench = load_bench()
    assert bench.main(["--data", str(tmp_path), "--json", "--quiet", "--filters", "vqf", "paper-ekf"]) == 0
    out = capsys.readouterr().out.strip().splitlines()
    assert "incl 6D" in "\n".join(out)  # the table
    result = json.loads(out[-1])
    assert result["trials"] == ["01_undisturbed_a", "02_disturbed_b"]
    vqf = result["filters"]["vqf"]
    assert vqf["role"] == "default" and set(vqf["incl_6d_deg"]) == {"undisturbed", "disturbed", "all"}
    assert vqf["incl_6d_deg"]["all"] < 1.0 and vqf["total_9d_deg"]["all"] < 3.0
    assert vqf["samples_per_s"] > 0
    ekf = result["filters"]["paper-ekf"]
    assert ekf["role"] == "paper" and ekf["total_9d_deg"] is None and ekf["heading_9d_deg"] is None


def test_bench_skips_clearly_without_data(tmp_path, capsys):
    bench = load_bench()
    assert bench.main(["--data", str(tmp_path / "missing"), "--json"]) == 0
    out = capsys.readouterr().out.strip().splitlines()
    assert "skipped" in out[0]
    assert json.loads(out[-1])["filters"] == {}
