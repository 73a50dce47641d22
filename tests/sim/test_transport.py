"""sim:// end to end: URL grammar, determinism, frames and their schedule, losses, dropouts, truth access."""

import numpy as np
import pytest

from bodypad.errors import SourceURLError
from bodypad.protocol import Framer, Hello, Sample, Status
from bodypad.sim import ScenarioError
from bodypad.transports import open_source
from tests.support.sim import decode, drain


def stream(url: str) -> bytes:
    return b"".join(c.data for c in drain(url)[1])


def test_same_seed_same_bytes_whatever_the_read_sizes(monkeypatch):
    url = "sim://fps-demo?speed=max&duration_s=4&seed=3&mag=true&loss=0.05"
    a = stream(url)
    import bodypad.transports.sim as sim_module

    monkeypatch.setattr(sim_module, "MAX_BLOCK_S", 0.013)  # other read sizes, page boundaries crossed mid-read
    assert stream(url) == a
    assert stream(url.replace("seed=3", "seed=4")) != a


def test_frames_schedule_and_sensor_names():
    source, chunks = drain("sim://slides-demo?speed=max&duration_s=4.5&rate_hz=100&sensors=4")
    assert source.sensor_names == {0: "chest", 1: "head", 2: "left_upper_arm", 3: "right_upper_arm"}
    framer = Framer()
    timed = [(c.t_s, p) for c in chunks for p in framer.feed(c.data)]
    hello_times = sorted({t for t, p in timed if isinstance(p, Hello)})
    status_times = sorted({t for t, p in timed if isinstance(p, Status)})
    assert hello_times == [0.0, 2.0, 4.0] and status_times == [1.0, 2.0, 3.0, 4.0]
    assert sum(isinstance(p, Sample) for _, p in timed) == 451 * 4
    assert len(chunks) == 451 and framer.stats.frames_bad == 0


def test_dropout_silences_a_sensor_and_status_counts_what_it_missed():
    source, sensors = decode("sim://still?speed=max&duration_s=4&dropout=2:1-2.5,5:3-3.2")
    seq = sensors[2]["seq"]
    assert len(seq) == 801 - 300
    assert not np.any((seq >= 200) & (seq < 500))  # ticks 200..499 = 1.0 s .. 2.495 s
    assert [s.dropped_samples for s in sensors[2]["statuses"]] == [300, 300]  # none sent at 1 s and 2 s
    assert [s.dropped_samples for s in sensors[5]["statuses"]] == [0, 0, 40]
    assert len(sensors[0]["seq"]) == 801
    assert len(sensors[2]["hellos"]) == 2  # the HELLO at 2 s fell inside the dropout


def test_truth_is_exposed_and_matches_the_stream():
    source, sensors = decode("sim://fps-demo?speed=max&duration_s=2&noise=none&jitter_us=0")
    sim = source.simulation
    assert {e.kind for e in sim.events} >= {"idle", "walk_in_place", "raise_hand", "jump", "heel_strike"}
    assert len(sim.heel_strikes_s["left"]) >= 4
    truth = sim.truth(np.array([0.0, 1.0]))
    assert truth.segment_quat.shape == (2, 14, 4) and truth.joint_m.shape == (2, 15, 3)
    ideal = sim.ideal(np.arange(401) / 200.0)
    np.testing.assert_allclose(sensors[0]["acc_m_s2"], ideal.acc_m_s2[:, 0], atol=16 * 9.80665 / 32768)


def test_scenario_file_url_and_duration_end(tmp_path):
    path = tmp_path / "moves.yaml"
    path.write_text("steps:\n  - {action: idle, duration_s: 1}\n  - {action: raise_hand, duration_s: 1.5}\n")
    source, chunks = drain(f"sim://{path}?speed=max&duration_s=end&sensors=1")
    assert chunks[-1].t_s == pytest.approx(2.5)
    assert source.motion.name == "moves"
    with pytest.raises(SourceURLError, match="goes on for ever"):
        open_source("sim://still?duration_s=end")
    path.write_text("steps:\n  - {action: fly, duration_s: 1}\n")
    with pytest.raises(ScenarioError, match=r"moves.yaml:2: steps\[0\].action"):
        open_source(f"sim://{path}")


@pytest.mark.parametrize("url,needle", [
    ("sim://fps-demo?color=red", "unknown option 'color'"),
    ("sim://fps-demo?noise=loud", "must be one of mpu6050"),
    ("sim://fps-demo?acc_range_g=3", "must be one of 2, 4, 8, 16"),
    ("sim://fps-demo?dropout=3", "is not ID:T0-T1"),
    ("sim://fps-demo?dropout=3:5-2", "0 <= T0 < T1"),
    ("sim://fps-demo?height_m=4", "between 0.8 and 2.5"),
    ("sim://fps-demo?file=x.bvh", "only for sim://bvh"),
    ("sim://bvh", "needs file=PATH"),
    ("sim://dance", "unknown simulated body"),
])
def test_bad_urls_restate_the_grammar(url, needle):
    with pytest.raises(SourceURLError) as info:
        open_source(url)
    assert needle in str(info.value) and "grammar: sim://" in str(info.value)


def test_missing_bvh_file_is_a_clear_error(tmp_path):
    from bodypad.sim import MotionFileError

    with pytest.raises(MotionFileError, match="cannot read the motion file"):
        open_source(f"sim://bvh?file={tmp_path / 'none.bvh'}")


def test_height_option_resizes_the_body():
    tall = open_source("sim://still?height_m=2.0").simulation.motion.skeleton
    assert tall.segment_length_m("left_thigh") == pytest.approx(0.245 * 2.0)
