"""`TruthPoseStage`: the simulator's ground truth in place of fusion and skeleton, for benchmarks and tests.

For each pipeline `Tick` it returns the simulator's ground-truth `Pose` at the tick's source time (segment
orientations, joint positions, angular velocities from `bodypad.sim.motion.kinematics`) and a ground-truth
gait state (stance while the ankle is within `stance_height_m` of its standing height; heel strikes from
the scenario; walking while the last heel strike is less than `walking_timeout_s` old; cadence over the last
`cadence_strikes` strikes). A segment is fresh when the sensor on it is not stale in the pipeline's sensor
table, so sensor dropouts show as stale features. It scores features and profiles against the simulator's
truth independently of fusion and skeleton errors.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from bodypad.core.pose import GaitState, LegGait, Pose
from bodypad.core.skeleton import JOINT_INDEX, SEGMENT_INDEX
from bodypad.pipeline.values import Tick


class TruthPoseStage:
    """Pipeline stage ``truth``, in place of fusion and skeleton: `Tick` -> `Pose`. See the module docstring."""

    name = "truth"

    def __init__(self, simulation: Any, *, stance_height_m: float = 0.02, walking_timeout_s: float = 0.8,
                 cadence_strikes: int = 4, block_s: float = 1.0) -> None:
        from bodypad.sim.motion import kinematics

        self._kinematics = kinematics
        self.sim = simulation
        self.rate_hz = float(simulation.rate_hz)
        self.stance_height_m = stance_height_m
        self.walking_timeout_s = walking_timeout_s
        self.cadence_strikes = cadence_strikes
        self.block = max(1, int(round(block_s * self.rate_hz)))
        self.ankle_rest_m = float(simulation.motion.skeleton.lengths_m["ankle_height_m"])
        strikes = simulation.heel_strikes_s
        self.strikes = {side: np.asarray(strikes.get(side, ()), dtype=float) for side in ("left", "right")}
        self.all_strikes = np.sort(np.concatenate(list(self.strikes.values())))
        # sensor id -> segment index
        self.sensor_segment = {i: SEGMENT_INDEX[p.segment] for i, p in enumerate(simulation.placements)}
        self._cache_start = -1
        self._cache: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None
        self._prev_t: float | None = None

    def _lookup(self, t_s: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        k = int(round(t_s * self.rate_hz))
        start = (k // self.block) * self.block
        if self._cache is None or start != self._cache_start:
            t = np.arange(start, start + self.block) / self.rate_hz
            truth = self.sim.truth(t)
            kin = self._kinematics(self.sim.motion, t)
            self._cache = (truth.segment_quat, truth.joint_m, kin.omega_rad_s)
            self._cache_start = start
        i = k - start
        q, j, w = self._cache
        return q[i], j[i], w[i]

    def gait(self, t_s: float, joint_m: np.ndarray) -> GaitState:
        """Ground-truth gait at `t_s` (seconds) for the pose with joints `joint_m` (15, 3)."""
        prev = -math.inf if self._prev_t is None else self._prev_t
        legs = {}
        for side in ("left", "right"):
            ankle_z = float(joint_m[JOINT_INDEX[f"{side}_ankle"], 2])
            phase = "stance" if ankle_z - self.ankle_rest_m <= self.stance_height_m else "swing"
            s = self.strikes[side]
            new = tuple(float(x) for x in s[(s > prev) & (s <= t_s)])
            legs[side] = LegGait(phase, new)
        past = self.all_strikes[self.all_strikes <= t_s]
        walking = past.size > 0 and t_s - past[-1] <= self.walking_timeout_s
        cadence = 0.0
        if walking and past.size >= 2:
            recent = past[-self.cadence_strikes:]
            gaps = np.diff(recent)
            # only the current bout: strikes no further apart than the walking timeout
            first = int(np.flatnonzero(np.concatenate([[True], gaps > self.walking_timeout_s]))[-1])
            recent = recent[first:]
            if recent.size >= 2:
                cadence = 60.0 * (recent.size - 1) / float(recent[-1] - recent[0])
        support = "left" if legs["left"].phase == "stance" or legs["right"].phase == "swing" else "right"
        return GaitState(legs["left"], legs["right"], support, bool(walking), cadence)

    def process(self, tick: Tick) -> Pose:
        t_s = float(tick.t_s)
        quat, joints, omega = self._lookup(t_s)
        fresh = np.zeros(len(SEGMENT_INDEX), dtype=bool)
        stale = set(tick.sensors.stale(t_s))
        for sid, seg in self.sensor_segment.items():
            fresh[seg] = sid not in stale
        gait = self.gait(t_s, joints)
        self._prev_t = t_s
        return Pose(t_s, joints, quat, fresh, omega, gait, calibrated=True)

    def close(self) -> None:
        """Nothing held."""

    def status(self) -> dict[str, Any]:
        return {"source": "simulator ground truth"}
