"""Synthetic bodies and IMU signal synthesis: the simulator behind ``sim://``.

- `scenario`: timed sequences of `actions` in YAML, blended into a smooth `Motion`
- `retarget`, `bvh`: a real motion capture clip as a `Motion` on bodypad's 15-joint body
- `imu`, `sensor_model`, `placement`: sensors on segments, their physics and their errors
- `simulation`: the body wearing its sensors; raw samples and ground truth

Everything here is deterministic for a given seed.
"""

from bodypad.sim.errors import MotionFileError, ScenarioError
from bodypad.sim.motion import Event, Kinematics, Motion, Pose, kinematics
from bodypad.sim.placement import DEFAULT_PLACEMENT, PAPER_PLACEMENT, Placement
from bodypad.sim.scenario import ScenarioMotion, builtin_names, describe_actions, load_scenario, read_scenario
from bodypad.sim.sensor_model import PRESETS, ImuErrorModel
from bodypad.sim.simulation import Dropout, SampleBlock, Simulation, Truth

__all__ = [
    "DEFAULT_PLACEMENT", "PAPER_PLACEMENT", "PRESETS", "Dropout", "Event", "ImuErrorModel", "Kinematics",
    "Motion", "MotionFileError", "Placement", "Pose", "SampleBlock", "ScenarioError", "ScenarioMotion",
    "Simulation", "Truth", "builtin_names", "describe_actions", "kinematics", "load_scenario", "read_scenario",
]
