"""Where the body is: the root (pelvis joint) in the world, tick by tick, from the planted foot or,
in a jump, from the take-off (paper §III-F, Algorithm 3, Fig. 8; eq. 9).

On the ground the support leg's ankle is planted and keeps still; the root hangs from it by inverse
kinematics up the support leg (eq. 9, ``P_root = P_ankle − Σ Q_S ⊗ V_S ⊗ Q_S⁻¹``, the joints relative
to the root given by forward kinematics, eq. 8), so the model walks. On a support switch the new
support ankle is planted where it is now, so the body does not jump; a planted ankle's height eases to
the standing ankle height (``FLOOR_EASE_S``) so the body does not drift up or down. SlimeVR places its
skeleton the same way, the planted foot fixed and the root following (SlimeVR/SlimeVR-Server,
``server/core/src/main/java/dev/slimevr/tracking/processor/skeleton/Localizer.kt``).

In a jump (`bodypad.core.jump`: the trunk sensor in free fall) the root leaves the planted foot and
follows the ballistic rise above the root's last position on the ground; at the landing the support
ankle is planted on the floor (ankle height) below where it comes down.

Positions are metres, world frame (z up). Pure: no clocks, times come in as ``t_s`` (source seconds).
"""

from __future__ import annotations

from collections.abc import Sequence

from bodypad.core.jump import JumpParams, JumpTracker
from bodypad.core.skeleton import JOINT_INDEX

__all__ = ["FLOOR_EASE_S", "Locomotion"]

#: Time constant (s) with which a planted ankle's height eases to the standing ankle height.
FLOOR_EASE_S = 0.5
_ANKLE = {side: JOINT_INDEX[f"{side}_ankle"] for side in ("left", "right")}


class Locomotion:
    """The root of the posed body: planted-foot walking and jump flight.

    `pelvis_height_m` the root's height when standing (where it starts, over the origin);
    `floor_m` the standing ankle height; `jump_params` the flight detector's thresholds.
    """

    def __init__(self, pelvis_height_m: float, floor_m: float, jump_params: JumpParams | None = None) -> None:
        self.pelvis_height_m = float(pelvis_height_m)
        self.floor_m = floor_m
        self.jump = JumpTracker(jump_params)
        self.reset()

    def reset(self) -> None:
        """Stand over the origin on the ground, nothing planted (a recenter, a new calibration)."""
        #: The root at the last tick, metres, world frame.
        self.root_m = [0.0, 0.0, self.pelvis_height_m]
        self._plant: tuple[str, list[float]] | None = None  # (support side, planted ankle position)
        self._plant_t_s = 0.0
        self._takeoff_m: list[float] | None = None
        self._landed = False
        self.jump.reset()

    def update(self, t_s: float, body_m: Sequence[Sequence[float]], support: str, support_down: bool,
               force_world_m_s2: tuple[float, float, float] | None) -> tuple[list[float], bool]:
        """The root at `t_s`, and whether the body is in the air.

        `body_m` every joint relative to the root (15, metres, `bodypad.core.kinematics.relative_joints`);
        `support` the support leg ("left" or "right"); `support_down` whether it is in stance (its planted
        ankle then eases to the floor); `force_world_m_s2` the trunk sensor's specific force in the world
        frame, or None without a new sample (`bodypad.core.jump.JumpTracker.update`)."""
        jump = self.jump
        before = jump.state
        state = jump.update(t_s, force_world_m_s2)
        if before == "ground" and state != "ground":
            self._takeoff_m = list(self.root_m)  # the root at the last tick on the ground
        elif before == "airborne" and state == "ground":
            self._plant = None  # landed: the support ankle is planted on the floor where it comes down
            self._landed = True
            self._takeoff_m = None
        if state == "airborne" and self._takeoff_m is not None:
            return self._fly(t_s), True
        return self._place(t_s, body_m, support, support_down), False

    def _fly(self, t_s: float) -> list[float]:
        """The body in the air: the root on its ballistic rise above the take-off point."""
        assert self._takeoff_m is not None
        x, y, z = self._takeoff_m
        self.root_m = [x + 0.0, y + 0.0, z + self.jump.rise_m(t_s)]
        return self.root_m

    def _place(self, t_s: float, body_m: Sequence[Sequence[float]], support: str, support_down: bool) -> list[float]:
        """The root from the planted support ankle (eq. 9)."""
        ax, ay, az = body_m[_ANKLE[support]]
        if self._plant is None or self._plant[0] != support:
            # plant the new support ankle where it is now: no jump at the switch
            px, py, pz = self.root_m
            self._plant = (support, [px + ax, py + ay, pz + az])
            self._plant_t_s = t_s
            if self._landed:  # back from a jump: the foot is on the floor, whatever the flight estimate said
                self._plant[1][2] = self.floor_m
                self._landed = False
        _, plant = self._plant
        if support_down:
            dt_s = max(t_s - self._plant_t_s, 0.0)
            floor = self.floor_m
            plant[2] += (floor - plant[2]) * min(1.0, dt_s / FLOOR_EASE_S)
        self._plant_t_s = t_s
        self.root_m = [plant[0] - ax, plant[1] - ay, plant[2] - az]
        return self.root_m
