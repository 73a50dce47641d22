"""The analysis subcommands end to end, through an argparse parser built the way cli.py builds it."""

from __future__ import annotations

import argparse
import json

import numpy as np
import pytest

from bodypad.analysis.compare import load_reference
from bodypad.analysis.errors import AnalysisError
from bodypad.analysis.track import PoseTrack, poses_from_session, read_csv, write_csv
from bodypad.cli import analysis as analysis_commands
from bodypad.core.skeleton import JOINTS
from bodypad.learned.correction import CorrectionModel
from tests.support.correction import biased


def run(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(prog="bodypad")
    analysis_commands.add_parsers(parser.add_subparsers(dest="command"))
    args = parser.parse_args(argv)
    return args.func(args)


@pytest.fixture()
def poses_csv(tmp_path, fps_track):
    return write_csv(fps_track, tmp_path / "poses.csv")


def test_export_bvh_and_csv(tmp_path, poses_csv, fps_track, capsys):
    assert run(["export", str(poses_csv), "--bvh", str(tmp_path / "out.bvh")]) == 0
    ref = load_reference(tmp_path / "out.bvh")
    assert np.abs(ref.joint_m - fps_track.joint_m).max() < 1e-3
    assert run(["export", str(poses_csv), "--csv", str(tmp_path / "again.csv")]) == 0
    assert np.allclose(read_csv(tmp_path / "again.csv").joint_m, fps_track.joint_m)
    assert "wrote" in capsys.readouterr().out


def test_export_needs_one_output(poses_csv):
    with pytest.raises(SystemExit):
        run(["export", str(poses_csv)])


def test_compare_prints_a_table_and_json(tmp_path, poses_csv, fps_track, capsys):
    shifted = PoseTrack(fps_track.t_s - 0.25, fps_track.joint_m + [0.1, 0.2, 0.0], fps_track.segment_quat)
    ref = write_csv(shifted, tmp_path / "ref.csv")
    assert run(["compare", str(poses_csv), str(ref), "--json"]) == 0
    result = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert result["lag_s"] == pytest.approx(0.25, abs=1e-3) and result["rmse_m"] < 1e-3
    assert set(result["joints"]) == set(JOINTS)
    assert run(["compare", str(poses_csv), str(ref), "--joints", "chest,left_wrist", "--plot",
                str(tmp_path / "c.png")]) == 0
    assert (tmp_path / "c.png").stat().st_size > 1000
    assert "left_wrist" in capsys.readouterr().out


def test_plot_command(tmp_path, poses_csv):
    pytest.importorskip("matplotlib")
    assert run(["plot", str(poses_csv), "--joints", "chest,head", "-o", str(tmp_path / "f.png")]) == 0
    assert (tmp_path / "f.png").read_bytes()[:4] == b"\x89PNG"


def test_train_correction_command(tmp_path, fps_sim, capsys):
    truth = fps_sim.truth(np.arange(0.0, 20.0, 0.04))
    mine = write_csv(PoseTrack(truth.t_s, biased(truth), truth.segment_quat), tmp_path / "mine.csv")
    ref = write_csv(PoseTrack.from_truth(truth), tmp_path / "ref.csv")
    model_path = tmp_path / "model.npz"
    assert run(["train-correction", str(mine), str(ref), "-o", str(model_path), "--hidden", "32",
                "--epochs", "300", "--patience", "20", "--lag-s", "0"]) == 0
    assert "validation RMSE" in capsys.readouterr().out
    model = CorrectionModel.load(model_path)
    assert model.hidden == 32 and model.meta["train"]["factor"] > 1.5


def test_unknown_joint_is_an_argparse_error(poses_csv, tmp_path):
    with pytest.raises(SystemExit):
        run(["plot", str(poses_csv), "--joints", "nose", "-o", str(tmp_path / "x.png")])


def test_session_poses_through_the_pipeline(tmp_path):
    from bodypad.files.session import SessionWriter
    from bodypad.pipeline import Pipeline
    from bodypad.transports import open_source

    url = "sim://fps-demo?speed=max&duration_s=3"
    path = tmp_path / "s.bpr"
    Pipeline(open_source(url), [], recorder=SessionWriter(path, source_url=url)).run()
    poses = poses_from_session(path)
    assert len(poses) > 100
    track = PoseTrack.from_poses(poses)
    assert track.joint_m.shape[1:] == (15, 3)


def test_learn_gesture_command(tmp_path, fps_sim, capsys):
    from bodypad.learned.gestures import GestureModel

    truth = fps_sim.truth(np.arange(0.0, 12.0, 0.02))
    poses = write_csv(PoseTrack.from_truth(truth), tmp_path / "g.csv")
    model = tmp_path / "gestures.npz"
    assert run(["learn-gesture", "wave", str(poses), "--windows", "1.0-1.8,3.0-3.8", "-o", str(model)]) == 0
    assert run(["learn-gesture", "wave", str(poses), "--windows", "5.0-5.8", "-o", str(model)]) == 0
    assert len(GestureModel.load(model).examples["wave"]) == 3
    assert "3 examples" in capsys.readouterr().out
    with pytest.raises(AnalysisError, match="outside"):
        run(["learn-gesture", "wave", str(poses), "--windows", "30-31", "-o", str(model)])
    with pytest.raises(SystemExit):
        run(["learn-gesture", "wave", str(poses), "--windows", "3-2", "-o", str(model)])
    for bad in ("my.wave", "wave_distance"):  # not declarable in a profile (gesture.NAME, gesture.NAME_distance)
        with pytest.raises(SystemExit):
            run(["learn-gesture", bad, str(poses), "--windows", "1.0-1.8", "-o", str(model)])
        assert "bad gesture name" in capsys.readouterr().err


def test_importing_the_analysis_modules_does_not_import_matplotlib():
    import subprocess
    import sys

    code = ("import sys, bodypad.analysis.plots, bodypad.analysis.compare, bodypad.analysis.export, "
            "bodypad.learned.correction, bodypad.learned.gestures, bodypad.cli.analysis; "
            "print('matplotlib' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"
