"""Walking: stance/swing per leg, double stance, support leg, heel strikes, cadence (paper §III-F, Algorithm 3).

Algorithm 3 of the paper switches the kinematics on the legs' phases: a leg is in stance (ST) from
its heel strike and in swing (SW) from its toe off; with both legs in stance (double stance, DS) the
leg that has just entered stance is the support leg; with one leg in stance it is the support leg
and the root of the lower body (inverse kinematics), so the model walks.

The phases come from whichever leg sensors are present (shin and/or thigh): the skeleton stage gives
each ankle's height relative to the pelvis, from the leg segments' orientations (forward kinematics
with the knee straight when only the thigh is sensed). The foot on the ground is the lower one, so a
leg is in swing while its ankle is more than ``swing_on_m`` above the other ankle (or already more
than ``early_swing_m`` while rising at a step's speed, ``early_rate_m_s``) and back in stance
(a heel strike, stamped at that tick) once it is within ``swing_off_m`` (hysteresis). This works for
walking over ground and for walking in place (the swing foot is lifted in both).

"Walking" starts as soon as a foot lifts into swing from standing, as in walk-in-place controls:
the first step's toe off, not its heel strike, so the game walks with the person's first step. Until
the other foot steps too the start is tentative: it ends when both feet have been down for
``confirm_s`` after that first step, when the lifted foot stays up longer than ``max_swing_s``, when
the same foot lifts again, or when both feet are off the ground (a jump is no step), so a single foot
lift or weight shift walks for at most that long; a foot lifting again within ``max_step_s`` of its
own last step starts nothing (tapping a foot is not walking). The other foot lifting within
``confirm_s`` of the first step's landing (or a heel strike following the other leg's) confirms it; confirmed
walking ends as soon as both feet have been down for ``stop_fraction`` of the last step interval (at
least ``min_stop_s``, at most ``max_stop_s``), so it stops within one step after the person stops.
Pure: no clocks, times come in as ``t_s`` (source seconds).
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass

import numpy as np

from bodypad.core.pose import GaitState, LegGait

__all__ = ["GaitParams", "GaitDetector", "SIDES"]

SIDES = ("left", "right")
#: A leg's state without heel strikes this tick, per phase (values: the same for every tick).
_NO_STRIKES = {"stance": LegGait("stance"), "swing": LegGait("swing")}


@dataclass(frozen=True)
class GaitParams:
    """Thresholds of the stance/swing detector (metres, seconds)."""

    swing_on_m: float = 0.04
    #: A foot rising fast is lifted for a step before it reaches `swing_on_m`: swing also starts above
    #: `early_swing_m` when the lift grew by at least `early_rate_m_s` over the last `rate_window_s`
    #: (a step's foot rises at 0.3-0.5 m/s there; a weight shift or sway moves it a few cm/s).
    early_swing_m: float = 0.025
    early_rate_m_s: float = 0.25
    rate_window_s: float = 0.04
    swing_off_m: float = 0.015
    min_phase_s: float = 0.08
    max_step_s: float = 1.5
    stop_fraction: float = 0.75
    min_stop_s: float = 0.3
    max_stop_s: float = 0.8
    #: A first step not followed by the other foot lifting ends "walking" this long after it lands, s.
    #: In walking the other foot leaves the ground within the double stance (about 0.1-0.25 s at 60-120
    #: steps/min: 10-12 % of the gait cycle per side, Perry & Burnfield, "Gait Analysis", 2nd ed., 2010).
    confirm_s: float = 0.4
    #: A first step whose foot stays up longer than this is no step (a swing lasts 0.3-0.6 s), s.
    max_swing_s: float = 0.9
    cadence_window: int = 4


class GaitDetector:
    """Per-tick gait state from the two ankles' heights relative to the pelvis (see the module docstring)."""

    def __init__(self, params: GaitParams | None = None) -> None:
        self.params = params or GaitParams()
        self.reset()

    def reset(self) -> None:
        """Forget everything: both legs in stance, left support, not walking."""
        self.phase = {"left": "stance", "right": "stance"}
        self.support = "left"
        self.walking = False
        #: Walking started by a first foot lift that the other foot has not confirmed yet.
        self.tentative = False
        self._lifted = {"left": -np.inf, "right": -np.inf}
        self._since = {"left": -np.inf, "right": -np.inf}
        self._lift_history: dict[str, deque[tuple[float, float]]] = {"left": deque(), "right": deque()}
        self._strikes: deque[tuple[float, str]] = deque(maxlen=self.params.cadence_window + 1)
        self._both_down_since: float | None = 0.0
        self.steps = 0
        self._interval_key: tuple[int, int] | None = None
        self._interval_s: float | None = None
        self._state: GaitState | None = None  # the last state returned

    @property
    def last_strike_s(self) -> float | None:
        return self._strikes[-1][0] if self._strikes else None

    def step_interval_s(self) -> float | None:
        """Median interval between consecutive heel strikes (either leg) over the window, seconds."""
        key = (self.steps, len(self._strikes))  # the window changes only at a heel strike
        if self._interval_key != key:
            if len(self._strikes) < 2:
                value = None
            else:
                times = [t for t, _ in self._strikes]
                value = float(np.median(np.diff(times)))
            self._interval_key, self._interval_s = key, value
        return self._interval_s

    def update(self, t_s: float, ankle_z_m: dict[str, float]) -> GaitState:
        """Advance to time `t_s` with each ankle's height relative to the pelvis (metres, world z)."""
        return self.advance(t_s, self._ankle_phases(t_s, ankle_z_m))

    def update_detected(self, t_s: float, phase: dict[str, str], strikes: dict[str, list[float]]) -> GaitState:
        """Advance to time `t_s` with phases and heel strikes found elsewhere (foot or trunk sensors:
        `bodypad.core.steps_foot`, `bodypad.core.steps_trunk`); strikes may be stamped before `t_s`."""
        events = sorted((t, leg) for leg in SIDES for t in strikes[leg])
        for t, leg in events:
            self._on_strike(t, leg)
        for side in SIDES:
            if phase[side] != self.phase[side]:
                self.phase[side] = phase[side]
                self._since[side] = t_s
        return self.advance(t_s, strikes)

    def _ankle_phases(self, t_s: float, ankle_z_m: dict[str, float]) -> dict[str, list[float]]:
        """Stance/swing from the ankle heights (module docstring); the heel strikes found at `t_s`."""
        p = self.params
        low = min(ankle_z_m["left"], ankle_z_m["right"])
        strikes: dict[str, list[float]] = {"left": [], "right": []}
        phase, since = self.phase, self._since
        for side in SIDES:
            lift = ankle_z_m[side] - low
            held = t_s - since[side] >= p.min_phase_s
            rising = self._lift_rate(side, t_s, lift) >= p.early_rate_m_s
            now = phase[side]
            if now == "stance" and held and (lift > p.swing_on_m or (lift > p.early_swing_m and rising)):
                phase[side] = "swing"
                since[side] = t_s
            elif now == "swing" and lift < p.swing_off_m and held:
                phase[side] = "stance"
                since[side] = t_s
                strikes[side].append(t_s)
                self._on_strike(t_s, side)
        return strikes

    def _lift_rate(self, side: str, t_s: float, lift_m: float) -> float:
        """How fast the lift of `side` grew over the last `rate_window_s` (m/s; 0 until that much is seen)."""
        history = self._lift_history[side]
        history.append((t_s, lift_m))
        window = self.params.rate_window_s
        while len(history) > 2 and t_s - history[1][0] >= window:
            history.popleft()
        t0, lift0 = history[0]
        return (lift_m - lift0) / (t_s - t0) if t_s - t0 >= window else 0.0

    def advance(self, t_s: float, strikes: dict[str, list[float]]) -> GaitState:
        """Support leg, walking and cadence at `t_s` once this tick's phases and `strikes` are in."""
        p = self.params
        left, right = self.phase["left"], self.phase["right"]
        if left == "swing" or right == "swing":  # `_on_lifts` acts on a foot in swing only
            self._on_lifts()
        if left == "stance" and right == "swing":
            self.support = "left"
        elif right == "stance" and left == "swing":
            self.support = "right"
        # Double stance: the leg that just struck is the support leg (set in _on_strike).
        both_down = left == "stance" and right == "stance"
        if both_down:
            if self._both_down_since is None:
                self._both_down_since = t_s
        else:
            self._both_down_since = None
        if self.walking and self.tentative:
            lifted = [s for s in SIDES if self.phase[s] == "swing"]
            if len(lifted) == 2 or any(t_s - self._since[s] > p.max_swing_s for s in lifted) or \
                    (both_down and self._both_down_since is not None and t_s - self._both_down_since >= p.confirm_s):
                self.walking = self.tentative = False
        elif self.walking:
            typical_s = self.step_interval_s() or p.max_step_s
            stop_s = float(min(max(p.stop_fraction * typical_s, p.min_stop_s), p.max_stop_s))
            strike_s = self.last_strike_s
            if (both_down and self._both_down_since is not None and t_s - self._both_down_since >= stop_s) or \
                    (strike_s is not None and t_s - strike_s > p.max_step_s):
                self.walking = False
        interval_s = self.step_interval_s() if self.walking else None
        cadence = 60.0 / interval_s if interval_s else 0.0
        left_strikes, right_strikes = strikes["left"], strikes["right"]
        left_gait = LegGait(left, tuple(left_strikes)) if left_strikes or left not in _NO_STRIKES else _NO_STRIKES[left]
        right_gait = LegGait(right, tuple(right_strikes)) if right_strikes or right not in _NO_STRIKES else \
            _NO_STRIKES[right]
        state = self._state
        if state is None or state.left is not left_gait or state.right is not right_gait or \
                state.support != self.support or state.walking != self.walking or state.cadence_steps_min != cadence:
            state = self._state = GaitState(left_gait, right_gait, self.support, self.walking, cadence)
        return state  # a state equal to the last tick's is that same (frozen) value

    def _on_strike(self, t_s: float, side: str) -> None:
        p = self.params
        prev = self._strikes[-1] if self._strikes else None
        if prev is not None and t_s - prev[0] > p.max_step_s:
            self._strikes.clear()
            prev = None
        self._strikes.append((t_s, side))
        self.support = side
        self.steps += 1
        if prev is not None and prev[1] != side:
            self.walking, self.tentative = True, False

    def _on_lifts(self) -> None:
        """Start or confirm walking on a foot that has entered swing since the last tick (module docstring)."""
        p = self.params
        for side in SIDES:
            if self.phase[side] != "swing" or self._lifted[side] == self._since[side]:
                continue
            t = self._lifted[side] = self._since[side]
            other = "right" if side == "left" else "left"
            # How long both feet were down before this lift (the double stance is still on record here).
            stood_s = t - self._both_down_since if self._both_down_since is not None else 0.0
            strike_s, strike_side = self._strikes[-1] if self._strikes else (None, None)
            recent = strike_s is not None and t - strike_s <= p.max_step_s
            if recent and strike_side == other and stood_s < p.confirm_s:  # the next step after the other foot's
                self.walking, self.tentative = True, False
            elif self.tentative and strike_side == side:  # the same foot again: tapping
                self.walking = self.tentative = False
            elif (not self.walking or self.tentative) and self.phase[other] == "stance" and \
                    not (recent and strike_side == side):
                self.walking, self.tentative = True, True  # the first step from standing (not a re-lift)
