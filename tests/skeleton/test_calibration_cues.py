"""The calibration's heading cue: the running average it keeps as rows arrive equals averaging them all."""

import math
import warnings

import numpy as np
import pytest

from bodypad.core.calibration import LEAN_MIN_DEG, _CueMean, _mean_of


@pytest.mark.parametrize("statistic", ["peak", "lean", "mean"])
def test_the_running_cue_mean_equals_the_mean_of_all_rows(statistic):
    rng = np.random.default_rng(7)
    cue, rows = _CueMean(statistic), []
    assert cue.mean() is None
    # small tilts first (none past the lean threshold), then growing swings that raise the peak
    scales = [0.2 * math.radians(LEAN_MIN_DEG)] * 5 + [0.02, 0.05, 0.05, 0.2, 0.1, 0.4, 0.3]
    for scale in scales:
        for _ in range(int(rng.integers(1, 30))):
            x, y = rng.normal(0.0, scale, 2).tolist()
            cue.append(x, y)
            rows.append((x, y))
        np.testing.assert_allclose(cue.mean(), _mean_of(np.array(rows), statistic), rtol=1e-12, atol=1e-15)
    cue.append(math.nan, 0.1)  # a bad row: the plain average decides (numpy warns that "peak" picks none)
    rows.append((math.nan, 0.1))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        np.testing.assert_array_equal(cue.mean(), _mean_of(np.array(rows), statistic))


def test_an_unknown_statistic_is_refused():
    with pytest.raises(ValueError, match="statistic must be"):
        _CueMean("median")
