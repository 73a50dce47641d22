"""Orientation filters behind one small interface, and the per-sensor front-end that runs them.

- `base.OrientationFilter`: ``update`` / ``update_batch`` / ``quat`` / ``get_state`` / ``set_state``;
- `vqf_filter.VqfFilter` ("vqf", the default): VQF, 6D or 9D, rest detection and bias estimation;
- `gravity_ekf.GravityEkfFilter` ("paper-ekf"): the paper's gravity EKF, eq. (2)–(5), (11)–(13);
- `algorithm2.Algorithm2Filter` ("paper-alg2"): the paper's Algorithm 2, eq. (14)/(15);
- `registry`: names to filters (`make_filter`);
- `screen.SampleScreen`: which samples are usable, used clipped or skipped, with their counts;
- `sensor.SensorFusion`: per-sensor screening, mount, start-up bias and status (`health`).

Quaternions are (w, x, y, z), sensor (or mounted frame) to world, world z-up.
"""

from bodypad.core.fusion.algorithm2 import Algorithm2Filter, Algorithm2Params
from bodypad.core.fusion.base import FusionConfigError, OrientationFilter
from bodypad.core.fusion.gravity_ekf import GravityEkfFilter, GravityEkfParams
from bodypad.core.fusion.health import FusionStatus, HealthParams, Phase
from bodypad.core.fusion.registry import DEFAULT_FILTER, FILTERS, filter_class, filter_names, make_filter
from bodypad.core.fusion.sensor import SensorFusion, SensorSpec
from bodypad.core.fusion.vqf_filter import VqfFilter, VqfParams, offline_quat

__all__ = [
    "Algorithm2Filter",
    "Algorithm2Params",
    "DEFAULT_FILTER",
    "FILTERS",
    "FusionConfigError",
    "FusionStatus",
    "GravityEkfFilter",
    "GravityEkfParams",
    "HealthParams",
    "OrientationFilter",
    "Phase",
    "SensorFusion",
    "SensorSpec",
    "VqfFilter",
    "VqfParams",
    "filter_class",
    "filter_names",
    "make_filter",
    "offline_quat",
]
