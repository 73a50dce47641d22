"""Sample screening on its own: each check's verdict, and the clean runs the batch path may skip it for."""

from __future__ import annotations

import math

import numpy as np
import pytest

from bodypad.core.frames import STANDARD_GRAVITY_M_S2 as G0
from bodypad.core.fusion import HealthParams
from bodypad.core.fusion import health as H
from bodypad.core.fusion.screen import SKIP, SKIP_BREAK, SampleScreen

RATE = 100.0
ACC_RANGE = 16 * G0
GYR_RANGE = math.radians(2000.0)


def _screen(use_mag: bool = False) -> SampleScreen:
    return SampleScreen(RATE, ACC_RANGE, GYR_RANGE, HealthParams(), use_mag)


def test_each_check_gives_its_verdict_and_counts_it():
    s = _screen(use_mag=True)
    acc, gyr, mag = (0.0, 0.0, G0), (0.01, 0.0, 0.0), (20.0, 0.0, -40.0)
    assert s.check(0.0, acc, gyr, mag) == (1 / RATE, True, mag, False)  # the first sample: the nominal step
    assert s.check(0.012, acc, (0.02, 0.0, 0.0), mag) == (0.012, True, mag, False)
    assert s.check(0.02, (math.nan, 0.0, G0), gyr, mag) == SKIP
    assert s.check(0.02, "abc", gyr, mag) == SKIP  # type: ignore[arg-type]
    assert s.check(0.01, acc, gyr, mag) == SKIP  # backwards in time
    assert s.check(0.5, acc, (0.03, 0.0, 0.0), mag) == (1 / RATE, True, mag, True)  # after a gap
    assert s.check(0.51, (ACC_RANGE, 0.0, 0.0), (0.04, 0.0, 0.0), None) == (pytest.approx(0.01), False, None, False)
    counts = s.counts
    assert (counts["samples"], counts["used"], counts["bad_value"], counts["bad_time"]) == (7, 4, 2, 1)
    assert (counts["gaps"], counts["acc_saturated"], counts["mag_missing"]) == (1, 1, 1)
    assert s.flags() >= {H.BAD_VALUE, H.BAD_TIME, H.GAP, H.ACC_SATURATED}


def test_a_stuck_sensor_breaks_the_data_and_is_flagged_while_it_lasts():
    s = _screen()
    acc, gyr = (0.1, 0.2, G0), (0.01, 0.02, 0.03)
    verdicts = [s.check(k / RATE, acc, gyr, None) for k in range(60)]
    stuck = [k for k, v in enumerate(verdicts) if v == SKIP_BREAK]
    assert stuck and stuck == list(range(stuck[0], 60)) and H.STUCK in s.flags()
    assert s.check(60 / RATE, (0.1, 0.2, 9.0), gyr, None)[0] is not None and H.STUCK not in s.flags()


def _spoiled(what: str, t, acc, gyr):
    """Copies of the arrays with sample 20 made into one the screening must correct."""
    t, acc, gyr = t.copy(), acc.copy(), gyr.copy()
    if what == "bad value":
        acc[20, 1] = math.nan
    elif what == "time backwards":
        t[20] = t[19]
    elif what == "gap":
        t[20:] += 1.0
    elif what == "repeated sample":
        acc[20], gyr[20] = acc[19], gyr[19]
    elif what == "saturated gyroscope":
        gyr[20, 2] = GYR_RANGE
    return t, acc, gyr


def test_clean_prefix_stops_at_the_first_sample_check_would_correct():
    rng = np.random.default_rng(0)
    n = 40
    t = np.arange(n) / RATE
    acc = np.array([0.0, 0.0, G0]) + rng.normal(0.0, 0.05, (n, 3))
    gyr = rng.normal(0.0, 0.01, (n, 3))
    for what in ("bad value", "time backwards", "gap", "repeated sample", "saturated gyroscope"):
        ts, a, g = _spoiled(what, t, acc, gyr)
        s = _screen()
        s.check(-1 / RATE, (0.0, 0.0, G0), (0.0, 0.0, 0.0), None)
        assert s.clean_prefix(ts, a, g, None) == 20, what
        # taking the clean run leaves what checking each of its samples leaves
        twin = _screen()
        twin.set_state(s.get_state())
        dts = s.take_clean(ts[:20], a[:20], g[:20])
        for k in range(20):
            dt_s, acc_ok, _, discontinuous = twin.check(float(ts[k]), a[k].tolist(), g[k].tolist(), None)
            assert (dt_s, acc_ok, discontinuous) == (dts[k], True, False), what
        assert twin.get_state() == s.get_state(), what
    assert _screen().clean_prefix(t, acc, gyr, None) == 0  # no sample yet: nothing to step from
    assert _screen(use_mag=True).clean_prefix(t, acc, gyr, None) == 0  # the magnetometer is used but missing
