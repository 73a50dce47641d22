"""Step (initial contact) detection from foot and trunk IMUs: the detectors on synthetic signals, and
body configurations with only foot sensors or only a trunk sensor through the real fusion and skeleton
stages on a simulated walk, against the simulator's heel strikes."""

import numpy as np
import pytest

from bodypad.core.frames import Mount
from bodypad.core.steps import StepSource
from bodypad.core.steps_foot import FootStepDetector, FootStepParams
from bodypad.core.steps_trunk import TrunkStepDetector, TrunkStepParams
from bodypad.files.body_config import BodyConfig, BodyConfigError, SensorBinding, parse_body_config
from bodypad.files.session import SessionWriter
from bodypad.pipeline import Pipeline
from bodypad.protocol import Hello, Sample, Scale, encode_packet
from bodypad.protocol.chunk import Chunk
from bodypad.sim.placement import FOOT_PLACEMENT, LOWER_BACK_PLACEMENT, PAPER_PLACEMENT
from bodypad.sim.simulation import Simulation
from bodypad.stages import pose_stages
from bodypad.stages.fusion import FusionStage
from bodypad.transports import open_source
from tests.support.stages import Keep

RATE_HZ = 100.0

# --- the detectors on synthetic signals -------------------------------------------------------


def _foot_signal(t, ic_s):
    """gyr_ml: a mid-swing peak 0.15 s before each contact, a dip 0.05 s after it; acc_pa: a 0.02 s
    spike at the contact (the heel's impact)."""
    gyr = np.zeros_like(t)
    acc = np.zeros_like(t)
    for c in ic_s:
        gyr += 5.0 * np.exp(-0.5 * ((t - (c - 0.15)) / 0.05) ** 2)
        gyr -= 3.0 * np.exp(-0.5 * ((t - (c + 0.05)) / 0.03) ** 2)
        acc += 20.0 * np.exp(-0.5 * ((t - c) / 0.01) ** 2)
    return gyr, acc


def test_foot_detector_finds_each_contact_at_the_acceleration_peak_within_its_latency():
    t = np.arange(0, 10, 1 / 204.8)
    ic_true = np.arange(1.0, 9.5, 1.1)
    gyr, acc = _foot_signal(t, ic_true)
    rng = np.random.default_rng(0)
    det = FootStepDetector()
    found, delays = [], []
    for ti, g, a in zip(t, gyr + rng.normal(0, 0.05, t.size), acc + rng.normal(0, 0.2, t.size), strict=True):
        ic = det.update(ti, g, a)
        if ic is not None:
            found.append(ic)
            delays.append(ti - ic)
    assert len(found) == len(ic_true)
    assert np.max(np.abs(np.array(found) - ic_true)) <= 1.5 / 204.8
    assert max(delays) <= det.params.latency_s + 1e-9


def test_foot_detector_phase_is_swing_between_the_swing_peak_and_the_contact():
    t = np.arange(0, 3, 0.01)
    gyr, acc = _foot_signal(t, [1.5])
    det = FootStepDetector()
    swing = []
    for ti, g, a in zip(t, gyr, acc, strict=True):
        det.update(ti, g, a)
        swing.append(det.phase == "swing")
    swing_t = t[swing]
    assert swing_t.size and 1.2 < swing_t[0] < 1.4 and 1.5 < swing_t[-1] <= 1.5 + det.params.latency_s


def test_foot_detector_ignores_standing_and_small_wobbles():
    rng = np.random.default_rng(1)
    t = np.arange(0, 10, 0.005)
    gyr = 1.0 * np.sin(2 * np.pi * 1.0 * t) + rng.normal(0, 0.1, t.size)  # below the swing threshold
    det = FootStepDetector(FootStepParams(swing_rad_s=2.0))
    assert all(det.update(ti, g, 0.0) is None for ti, g in zip(t, gyr, strict=True))


def test_trunk_detector_finds_the_vertical_acceleration_peaks_and_the_side_from_the_yaw_rate():
    t = np.arange(0, 12, 1 / RATE_HZ)
    step_s = 0.55
    ic_true = np.arange(1.0, 11.0, step_s)
    # one upward push per step, the yaw rate's sign alternating with the side (left: negative)
    acc_v = sum(2.0 * np.exp(-0.5 * ((t - c) / 0.06) ** 2) for c in ic_true) - 2.0 * 0.06 * np.sqrt(2 * np.pi) / step_s
    sides = ["left" if k % 2 == 0 else "right" for k in range(ic_true.size)]
    yaw = -0.3 * np.cos(np.pi * (t - ic_true[0]) / step_s)
    rng = np.random.default_rng(2)
    det = TrunkStepDetector()
    found, delays = [], []
    for ti, a, y in zip(t, acc_v + rng.normal(0, 0.1, t.size), yaw + rng.normal(0, 0.02, t.size), strict=True):
        hit = det.update(ti, a, y)
        if hit is not None:
            found.append(hit)
            delays.append(ti - hit[0])
    # the first contact may fall in the detector's start-up window (it needs 2 x 3 sigma of history)
    times = np.array([f[0] for f in found])
    assert len(found) >= ic_true.size - 1
    matched = [int(np.argmin(np.abs(ic_true - x))) for x in times]
    assert np.max(np.abs(times - ic_true[matched])) <= 2.5 / RATE_HZ  # the peak's sample, give or take noise
    assert [f[1] for f in found] == [sides[k] for k in matched]
    assert max(delays) <= det.params.latency_s + 1e-9


def test_trunk_detector_alternates_sides_without_a_yaw_rate_and_ignores_standing():
    t = np.arange(0, 8, 0.01)
    acc_v = 1.5 * np.cos(2 * np.pi * t / 0.5)
    det = TrunkStepDetector()
    hits = [h for ti, a in zip(t, acc_v, strict=True) if (h := det.update(ti, a)) is not None]
    assert len(hits) >= 12
    assert all(a[1] != b[1] for a, b in zip(hits, hits[1:], strict=False))
    quiet = TrunkStepDetector(TrunkStepParams())
    rng = np.random.default_rng(3)
    assert all(quiet.update(ti, a, 0.0) is None for ti, a in zip(t, rng.normal(0, 0.1, t.size), strict=True))


def test_step_source_prefers_feet_then_legs_then_the_lower_back_then_the_chest():
    assert StepSource.for_sites({0: "chest", 1: "left_foot", 2: "right_foot", 3: "left_shin"}).kind == "feet"
    assert StepSource.for_sites({0: "chest", 8: "left_shin", 9: "right_shin"}) is None
    assert StepSource.for_sites({0: "chest", 5: "pelvis", 1: "left_foot"}).sensor_ids == {"trunk": 5}
    assert StepSource.for_sites({0: "chest", 1: "head"}).sensor_ids == {"trunk": 0}
    assert StepSource.for_sites({1: "head"}) is None


def test_body_config_accepts_foot_and_lower_back_sites():
    body = parse_body_config({"sensors": [{"id": 0, "segment": "pelvis"}, {"id": 1, "segment": "left_foot"},
                                          {"id": 2, "segment": "right_foot"}], "pelvis": "sensor"})
    assert body.segment_by_sensor == {0: "pelvis", 1: "left_foot", 2: "right_foot"}
    with pytest.raises(BodyConfigError, match=r"pelvis: expected another mode when no sensor is on the pelvis"):
        parse_body_config({"sensors": [{"id": 1, "segment": "left_foot"}], "pelvis": "sensor"})
    with pytest.raises(BodyConfigError, match=r"sensors\[0\]\.segment: expected one of .*left_foot"):
        parse_body_config({"sensors": [{"id": 1, "segment": "left_toe"}], "pelvis": "fixed"})


# --- through fusion and the skeleton stage on a simulated walk ---------------------------------


def test_fusion_passes_each_updated_sensors_latest_sample_in_the_mounted_frame(tmp_path):
    path = tmp_path / "s.bpr"
    hello = Hello(5, 1, 16, 2000, 0, 100, (1, 0, 0), 1)
    with SessionWriter(path, {}) as writer:
        writer.write_chunk(Chunk(0.0, encode_packet(hello)))
        for i in range(10):
            writer.write_chunk(Chunk(0.01 * (i + 1), encode_packet(Sample(5, i, i * 10_000, (100, 200 + i, 2048),
                                                                          (-30, 40, 50)))))
    mount = Mount.parse("+X-Z+Y")
    keep = Keep()
    Pipeline(open_source(f"replay://{path}?speed=max"), [FusionStage(mounts={5: mount}), keep]).run()
    last = keep.values[-1]
    scale = Scale.from_hello(hello)
    assert last.updated == {5}
    np.testing.assert_allclose(last.acc_m_s2[5], mount.apply(np.array([100, 209, 2048]) * scale.acc_m_s2_per_count))
    np.testing.assert_allclose(last.gyr_rad_s[5], mount.apply(np.array([-30, 40, 50]) * scale.gyr_rad_s_per_count))

WALK = """\
name: stand-walk-stand
steps:
  - {action: idle, duration_s: 2}
  - {action: walk, cadence_spm: 110, speed_m_s: 1.2, duration_s: 8, blend_s: 0.5}
  - {action: idle, duration_s: 3, blend_s: 0.5}
"""


def _walk(tmp_path, placements, pelvis="fixed", seed=4, options="", tick_s=0.0):
    path = tmp_path / "walk.yaml"
    path.write_text(WALK)
    n = len(placements)
    source = open_source(f"sim://{path}?speed=max&duration_s=end&mount=aligned&seed={seed}&rate_hz={RATE_HZ:g}"
                         f"&sensors={n}{options}")
    source.simulation = Simulation(source.motion, rate_hz=RATE_HZ, n_sensors=n, placements=placements,
                                   noise="mpu6050", seed=seed, mount="aligned",
                                   dropouts=source.simulation.dropouts)
    source.sensor_names = dict(source.simulation.sensor_names)
    source.tick_s = tick_s  # > 0: ticks of that much time, as a replay at full speed makes them
    body = BodyConfig(sensors=tuple(SensorBinding(i, p.name) for i, p in enumerate(placements)), pelvis=pelvis)
    stages = pose_stages(None, body, None, calibrate=False)
    keep = Keep()
    Pipeline(source, [*stages, keep]).run()
    found = {side: np.array([t for p in keep.values if p.gait for t in getattr(p.gait, side).heel_strikes_s])
             for side in ("left", "right")}
    return source.simulation.heel_strikes_s, found, keep.values


def _nearest_error_s(truth, found):
    return np.array([np.min(np.abs(found - t)) if found.size else np.inf for t in truth])


#: Foot sensors: contacts within this of the simulator's heel strikes (the simulated foot rides on the
#: shin, so the gyroscope dip lies right at the strike).
FOOT_TOLERANCE_S = 0.03
#: The first step from standing (half amplitude: a slow, shallow swing, and a shin-borne "foot" whose
#: rate keeps falling into stance) is found, but later: within this.
FIRST_STEP_TOLERANCE_S = 0.4
#: Trunk sensors: the simulated pelvis is lowest (pushed up hardest) 6 % of a stride after the strike,
#: where the detector puts the contact; stated tolerance 0.1 s.
TRUNK_TOLERANCE_S = 0.1


def test_ticks_of_many_samples_give_the_heel_strikes_ticks_of_one_sample_give(tmp_path):
    # A replay at full speed poses every 20 ms (a live run that fell behind, a whole backlog): the foot
    # detectors still see every sample, at its own time, and find the same contacts.
    _, per_sample, _ = _walk(tmp_path, FOOT_PLACEMENT)
    _, folded, _ = _walk(tmp_path, FOOT_PLACEMENT, tick_s=0.04)
    for side in ("left", "right"):
        assert folded[side].size == per_sample[side].size > 5
        # sample times come from the device clock's spacing in a folded tick, from arrival otherwise
        np.testing.assert_allclose(folded[side], per_sample[side], atol=1e-3)


def test_only_foot_sensors_give_every_heel_strike_of_the_walk(tmp_path):
    truth, found, poses = _walk(tmp_path, FOOT_PLACEMENT)
    first = min(truth["left"].min(), truth["right"].min())
    for side in ("left", "right"):
        err = _nearest_error_s(truth[side], found[side])
        tolerance = np.where(truth[side] == first, FIRST_STEP_TOLERANCE_S, FOOT_TOLERANCE_S)
        assert np.all(err <= tolerance), (side, truth[side], found[side])
        # at most the half-amplitude steps of gait initiation and termination on top
        assert found[side].size <= truth[side].size + 1
    walking = [p.t_s for p in poses if p.gait.walking]
    last = max(truth["left"].max(), truth["right"].max())
    assert walking and walking[0] <= min(truth["left"].min(), truth["right"].min()) + 0.05
    assert walking[-1] <= last + 1.6  # the ramp-out step, then one step's stop time


@pytest.mark.parametrize("tick_s", [0.0, 0.02])
def test_only_a_lower_back_sensor_gives_the_steps_of_the_walk(tmp_path, tick_s):
    truth, found, poses = _walk(tmp_path, (LOWER_BACK_PLACEMENT,), pelvis="sensor", tick_s=tick_s)
    every_truth = np.sort(np.concatenate([truth["left"], truth["right"]]))
    every_found = np.sort(np.concatenate([found["left"], found["right"]]))
    err = _nearest_error_s(every_truth, every_found)
    tolerance = np.where(every_truth == every_truth[0], FIRST_STEP_TOLERANCE_S, TRUNK_TOLERANCE_S)
    assert np.all(err <= tolerance), (every_truth, every_found)
    assert every_found.size <= every_truth.size + 2
    assert any(p.gait.walking for p in poses) and not poses[-1].gait.walking
    cadence = [p.gait.cadence_steps_min for p in poses if p.gait.walking and p.gait.cadence_steps_min]
    assert abs(np.median(cadence) - 110.0) < 5.0


def test_only_a_chest_sensor_gives_steps_on_the_right_sides(tmp_path):
    truth, found, _ = _walk(tmp_path, (PAPER_PLACEMENT[0],), pelvis="chest_heading")
    first = min(truth["left"].min(), truth["right"].min())
    for side in ("left", "right"):
        err = _nearest_error_s(truth[side], found[side])
        tolerance = np.where(truth[side] == first, FIRST_STEP_TOLERANCE_S, TRUNK_TOLERANCE_S)
        assert np.all(err <= tolerance), (side, truth[side], found[side])


def test_features_of_a_foot_only_body_say_walking_and_go_stale_with_a_silent_foot(tmp_path):
    from dataclasses import replace

    from bodypad.core.features import compute_features, initial_state

    _, _, poses = _walk(tmp_path, FOOT_PLACEMENT)
    state, walking_fresh = initial_state(), []
    for pose in poses:
        frame, state = compute_features(pose, state)
        walking_fresh.append((frame["gait.walking"].value, frame["gait.walking"].fresh))
        assert frame["left_leg.step"].fresh and frame["body.airborne"].fresh
    assert all(fresh for _, fresh in walking_fresh)
    assert any(value for value, _ in walking_fresh)  # the walk is seen through the features
    silent = replace(poses[-1], gait=replace(poses[-1].gait, sensors_fresh=False))
    frame, _ = compute_features(silent, state)
    assert not frame["gait.walking"].fresh and not frame["right_leg.stance"].fresh


def test_the_stage_marks_foot_gait_stale_when_a_foot_sensor_falls_silent(tmp_path):
    _, _, poses = _walk(tmp_path, FOOT_PLACEMENT, options="&dropout=1:3-600")  # the right foot from 3 s
    assert all(p.gait.source == "feet" for p in poses)
    before = [p.gait.sensors_fresh for p in poses if 1.0 < p.t_s < 3.0]
    after = [p.gait.sensors_fresh for p in poses if p.t_s > 3.0 + 0.25 + 0.05]
    assert before and all(before)
    assert after and not any(after)
