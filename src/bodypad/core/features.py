"""Posture features: every feature of `bodypad.core.feature_catalog`, computed from one `Pose`.

`compute_features(pose, state, params)` returns this tick's frame (a `bodypad.core.feature_frame.FeatureFrame`
of the catalogue's features, filled slot by slot) and the state to pass on the next tick (the
previous hand positions for the swipe velocity, swipe strokes, the raised-hand hysteresis).
Pure: no clock, no I/O; time comes from `Pose.t_s` (seconds, source clock).

Frames and signs (DESIGN.md "Conventions", catalogue docstring): world z up; the body's heading
frame is the chest's heading about world z (`heading_deg`), with forward ``f = (cos h, sin h, 0)``
and left ``l = (-sin h, cos h, 0)``.

- Lean (chest segment): the chest's up axis ``u = R_chest·z`` written in the heading frame,
  ``roll = atan2(-u·l, u·z)`` (positive leaning right: a right-hand rotation about forward takes
  up towards -left), ``pitch = atan2(u·f, u·z)`` (positive leaning forward: about the left axis).
- Twist: chest heading minus pelvis heading, wrapped to (-180, 180], positive to the left. The
  pelvis heading comes from the pelvis segments when a sensor drives them, else from the thighs
  (the paper's placement has no pelvis sensor, §IV).
- Turn rate: the chest's angular velocity about world z (`Pose.segment_rate_rad_s`), deg/s, left +.
- Head: the head relative to the chest, ``q_chest* ⊗ q_head``, as intrinsic z-y-x angles
  (yaw about up, left +; pitch about left, looking down +; roll about forward, right shoulder +).
- Hands (joint positions): wrist height above the head joint and the shoulder (m); raised with
  hysteresis on the height above the head; elevation = angle of shoulder->elbow from straight
  down (deg); forward reach = (wrist - shoulder)·f (m); hands distance between the wrists (m).
- Swipe: the wrist's lateral position relative to the chest joint along the user's right
  (``-l``), differentiated between ticks and low-passed (`FeatureParams.swipe_smoothing_s`);
  positive towards the user's right, as on a screen. A stroke starts when the speed passes
  `swipe_start_speed_m_s`; a swipe event fires once per stroke when its travel reaches
  `swipe_min_travel_m` and its peak speed `swipe_min_peak_speed_m_s`, with the hand in front of the
  body (`swipe_min_reach_m`). A stroke opposite to a swipe
  that starts within `swipe_return_s` of it is the hand coming back and fires nothing.
- Legs and gait: from `Pose.gait` (paper §III-F, Algorithm 3): step = heel strikes since the
  previous pose, stance = phase, walking and cadence as the gait state says, airborne = both legs
  in swing. Crouch = knee flexion (angle between thigh and shin, joint positions) of the straighter
  leg, deg.

Relative features (lean, twist, head angles) are measured from `NeutralPosture` in the state:
zero by default (the calibrated N-pose is the neutral); `recenter(state)` makes the angles of the
last tick the new neutral. This is the one neutral: a profile's ``recenter`` action and the run's
``r`` key both end here (`bodypad.stages.features.FeaturesStage.handle_request`).

Freshness: a feature is fresh when every segment it reads was driven by a live, calibrated sensor
this tick (`Pose.segment_fresh`; the clavicles count as the chest, rigid with it), and, for gait
features, when `Pose.gait` is present. With `FeatureParams.rom_flag_stale` a segment outside its
range of motion (`Pose.rom_flagged`, paper §III-D) also makes its features stale.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field, replace
from typing import NamedTuple

import numpy as np

from bodypad.core.feature_frame import CATALOGUE, FeatureFrame
from bodypad.core.pose import Pose
from bodypad.core.scalar import clamp_unit, conj_mul, norm, sub, vector_angle_rad
from bodypad.core.skeleton import JOINT_INDEX, SEGMENT_INDEX

SIDES = ("left", "right")

_J = JOINT_INDEX
_S = SEGMENT_INDEX
#: Feature name -> slot in the frame (`bodypad.core.feature_frame.CATALOGUE`).
_SLOT = CATALOGUE.index
#: Segments without a sensor of their own that move rigidly with another (skeleton module docstring).
_RIGID_WITH = {"left_clavicle": "chest", "right_clavicle": "chest"}

#: A 3-vector or a quaternion (w, x, y, z) as plain floats (a list, a tuple or a 1-D array).
Vector = Sequence[float] | np.ndarray


def _fresh_index(segment: str) -> int:
    """The index in `Pose.segment_fresh` that says whether `segment` was sensed (a clavicle: the chest's)."""
    return _S[_RIGID_WITH.get(segment, segment)]


class _HandSlots(NamedTuple):
    """The frame slots of one hand's features (``left_hand.raised`` ...)."""

    height_above_head_m: int
    height_above_shoulder_m: int
    raised: int
    elevation_deg: int
    forward_reach_m: int
    swipe_velocity_m_s: int
    swipe_left: int
    swipe_right: int


class _Side(NamedTuple):
    """What the features of one side read: segment indices (for freshness), joint indices; their frame slots."""

    clavicle: int
    upper_arm: int
    forearm: int
    thigh: int
    shin: int
    shoulder: int
    elbow: int
    wrist: int
    hip: int
    knee: int
    ankle: int
    hand: _HandSlots
    step: int
    stance: int


def _side(side: str) -> _Side:
    def seg(name: str) -> int:
        return _fresh_index(f"{side}_{name}")

    def joint(name: str) -> int:
        return _J[f"{side}_{name}"]

    h = f"{side}_hand"
    return _Side(
        seg("clavicle"), seg("upper_arm"), seg("forearm"), seg("thigh"), seg("shin"),
        joint("shoulder"), joint("elbow"), joint("wrist"), joint("hip"), joint("knee"), joint("ankle"),
        _HandSlots(*(_SLOT[f"{h}.{f}"] for f in _HandSlots._fields)),
        _SLOT[f"{side}_leg.step"], _SLOT[f"{side}_leg.stance"])


#: Index lookups done once: compute_features runs every tick.
_LEFT, _RIGHT = _side("left"), _side("right")
_CHEST, _HEAD = _fresh_index("chest"), _fresh_index("head")
_PELVIS = (_fresh_index("left_pelvis"), _fresh_index("right_pelvis"))
_THIGHS = (_LEFT.thigh, _RIGHT.thigh)
_J_CHEST, _J_HEAD = _J["chest"], _J["head"]
_LEAN_ROLL, _LEAN_PITCH, _TWIST, _TURN_RATE = (
    _SLOT[f"torso.{f}"] for f in ("lean_roll_deg", "lean_pitch_deg", "twist_deg", "turn_rate_deg_s"))
_HEAD_YAW, _HEAD_PITCH, _HEAD_ROLL = (_SLOT[f"head.{f}"] for f in ("yaw_deg", "pitch_deg", "roll_deg"))
_HANDS_DISTANCE = _SLOT["hands.distance_m"]
_WALKING, _CADENCE = _SLOT["gait.walking"], _SLOT["gait.cadence_steps_min"]
_CROUCH, _AIRBORNE = _SLOT["body.crouch_deg"], _SLOT["body.airborne"]
_N_SLOTS = len(CATALOGUE)
_DOWN = (0.0, 0.0, -1.0)


@dataclass(frozen=True, slots=True)
class FeatureParams:
    """Tunables of the feature computation, with units."""

    #: A hand is ``raised`` once the wrist is this far above the head joint, m ...
    raised_above_head_m: float = 0.10
    #: ... and stays raised until it drops below this, m (hysteresis).
    raised_release_m: float = 0.05
    #: Time constant of the first-order low-pass on the swipe velocity, s.
    swipe_smoothing_s: float = 0.03
    #: Lateral wrist speed that starts a stroke (and below half of which it ends), m/s.
    swipe_start_speed_m_s: float = 0.4
    #: Lateral travel of a stroke that makes it a swipe, m.
    swipe_min_travel_m: float = 0.30
    #: Peak lateral speed a stroke must reach to be a swipe, m/s.
    swipe_min_peak_speed_m_s: float = 1.2
    #: A swipe moves sideways: its rise or drop (wrist height against the shoulder) may be at most this
    #: fraction of its lateral travel (raising the arm to start, or dropping it after, is no swipe).
    swipe_max_rise_ratio: float = 0.5
    #: A stroke opposite to a swipe starting within this time after it is the return, not a swipe, s.
    swipe_return_s: float = 0.8
    #: A swipe is made with the hand in front of the body: its forward reach (wrist ahead of the shoulder)
    #: must be at least this when it fires, m. Raising an arm out to the side also moves the wrist
    #: sideways, but in the body's plane (reach near 0).
    swipe_min_reach_m: float = 0.25
    #: A gap between poses longer than this restarts the velocity estimate (no velocity across it), s.
    max_gap_s: float = 0.25
    #: Treat segments flagged outside their range of motion as stale.
    rom_flag_stale: bool = False


@dataclass(frozen=True, slots=True)
class NeutralPosture:
    """The zero of the relative features, degrees (absolute angles measured at the neutral posture)."""

    lean_roll_deg: float = 0.0
    lean_pitch_deg: float = 0.0
    twist_deg: float = 0.0
    head_yaw_deg: float = 0.0
    head_pitch_deg: float = 0.0
    head_roll_deg: float = 0.0


@dataclass(frozen=True, slots=True)
class HandState:
    """One hand's memory between ticks: lateral position (m, + right), smoothed velocity (m/s),
    the current stroke (direction +1/-1, 0 none; start position m; peak speed m/s; fired), the
    last swipe (direction, time s) and the raised hysteresis."""

    lateral_m: float | None = None
    velocity_m_s: float = 0.0
    stroke_dir: int = 0
    stroke_start_m: float = 0.0
    stroke_start_z_m: float = 0.0
    height_m: float = 0.0
    stroke_peak_m_s: float = 0.0
    stroke_fired: bool = False
    stroke_is_return: bool = False
    last_swipe_dir: int = 0
    last_swipe_t_s: float = -math.inf
    raised: bool = False


@dataclass(frozen=True, slots=True)
class FeatureState:
    """What `compute_features` carries from one tick to the next."""

    t_s: float | None = None
    neutral: NeutralPosture = field(default_factory=NeutralPosture)
    #: The absolute (not neutral-relative) angles of the last tick, for `recenter`; None before any.
    last_absolute: NeutralPosture | None = None
    left: HandState = field(default_factory=HandState)
    right: HandState = field(default_factory=HandState)


def initial_state(neutral: NeutralPosture | None = None) -> FeatureState:
    """The state before the first pose, with an optional neutral posture."""
    return FeatureState(neutral=neutral or NeutralPosture())


def recenter(state: FeatureState) -> FeatureState:
    """The last tick's absolute angles become the neutral posture (unchanged before any tick)."""
    if state.last_absolute is None:
        return state
    return replace(state, neutral=state.last_absolute)


# --------------------------------------------------------------------------------------- geometry
def wrap_deg(angle_deg: float) -> float:
    """An angle wrapped to (-180, 180], degrees."""
    wrapped = math.fmod(angle_deg + 180.0, 360.0)
    if wrapped <= 0.0:
        wrapped += 360.0
    return wrapped - 180.0


def heading_deg(q: Vector) -> float:
    """Heading about world z of a segment-to-world quaternion (w, x, y, z), degrees, left (CCW) +.

    From the decomposition ``q = q_heading ⊗ q_tilt`` with ``q_tilt`` about a horizontal axis:
    heading = ``2·atan2(z, w)`` (`bodypad.core.quat.heading_inclination`).
    """
    return wrap_deg(math.degrees(2.0 * math.atan2(float(q[3]), float(q[0]))))


# The geometry below works on plain floats (`bodypad.core.scalar`): for one 3-vector or quaternion per
# call, math on floats is several times faster than numpy's per-call overhead. `_lean` and `zyx_deg`
# compute only the entries of the rotation matrix (`bodypad.core.scalar.to_matrix`) that they read.
def _lean(q: Vector) -> tuple[float, float, float, float, float]:
    """`lean_deg` of the chest, and the cosine and sine of its heading (the heading frame's forward)."""
    h = heading_deg(q)
    w, x, y, z = q
    n2 = w * w + x * x + y * y + z * z
    s = 2.0 / n2 if n2 > 0.0 else float("nan")
    # the up axis R·z, the matrix's last column
    up_x, up_y, up_z = s * (x * z + w * y), s * (y * z - w * x), 1 - s * (x * x + y * y)
    hr = math.radians(h)
    cos_h, sin_h = math.cos(hr), math.sin(hr)
    u_f = up_x * cos_h + up_y * sin_h  # along forward (cos h, sin h, 0)
    u_l = up_x * -sin_h + up_y * cos_h  # along left (-sin h, cos h, 0)
    return math.degrees(math.atan2(-u_l, up_z)), math.degrees(math.atan2(u_f, up_z)), h, cos_h, sin_h


def lean_deg(q_chest: Vector) -> tuple[float, float, float]:
    """``(roll, pitch, heading)`` of the chest, degrees: roll right +, pitch forward +, heading left +."""
    roll, pitch, h, _, _ = _lean(q_chest)
    return roll, pitch, h


def zyx_deg(q: Vector) -> tuple[float, float, float]:
    """Intrinsic z-y-x angles ``(yaw, pitch, roll)`` in degrees of ``R = Rz(yaw)·Ry(p)·Rx(roll)``,
    with pitch reported positive looking down: the rotation about +y that takes forward (x) down."""
    w, x, y, z = q
    n2 = w * w + x * x + y * y + z * z
    s = 2.0 / n2 if n2 > 0.0 else float("nan")
    # the matrix's first column and last row
    m00, m10, m20 = 1 - s * (y * y + z * z), s * (x * y + w * z), s * (x * z - w * y)
    m21, m22 = s * (y * z + w * x), 1 - s * (x * x + y * y)
    yaw = math.atan2(m10, m00)
    pitch = math.asin(clamp_unit(-m20))
    roll = math.atan2(m21, m22)
    return math.degrees(yaw), math.degrees(pitch), math.degrees(roll)


def _bend_deg(a: Vector, b: Vector, c: Vector) -> float:
    """How far the chain of points a -> b -> c bends at b: the angle between b - a and c - b, degrees."""
    return math.degrees(vector_angle_rad((b[0] - a[0], b[1] - a[1], b[2] - a[2]),
                                         (c[0] - b[0], c[1] - b[1], c[2] - b[2])))


def _mean_heading_deg(quats: Sequence[Vector], indices: Iterable[int]) -> float:
    """The circular mean of the headings (`heading_deg`) of ``quats[i]`` for i in `indices`, degrees."""
    sin_sum = cos_sum = 0.0
    for i in indices:
        r = math.radians(heading_deg(quats[i]))
        sin_sum += math.sin(r)
        cos_sum += math.cos(r)
    return math.degrees(math.atan2(sin_sum, cos_sum))


# --------------------------------------------------------------------------------------- features
def compute_features(pose: Pose, state: FeatureState | None = None,
                     params: FeatureParams | None = None) -> tuple[FeatureFrame, FeatureState]:
    """Every catalogue feature for `pose`, and the state for the next tick (module docstring)."""
    state = state if state is not None else FeatureState()
    p = params if params is not None else FeatureParams()
    sensed = np.asarray(pose.segment_fresh, dtype=bool)
    if p.rom_flag_stale:
        sensed = sensed & ~np.asarray(pose.rom_flagged, dtype=bool)
    # Plain Python values, converted once: the geometry below works on one vector at a time.
    ok: list[bool] = sensed.tolist()
    quat: list[list[float]] = np.asarray(pose.segment_quat, dtype=np.float64).tolist()
    joint: list[list[float]] = np.asarray(pose.joint_m, dtype=np.float64).tolist()
    n = state.neutral
    # the frame, slot by slot: every slot is written below
    values: list[float | int | bool] = [0.0] * _N_SLOTS
    fresh: list[bool] = [False] * _N_SLOTS

    # torso ---------------------------------------------------------------------------------
    chest_ok = ok[_CHEST]
    # the chest's heading frame: forward (cos h, sin h, 0), the user's right (sin h, -cos h, 0)
    roll, pitch, chest_heading, cos_h, sin_h = _lean(quat[_CHEST])
    # the pelvis heading from the sensed pelvis segments, else from the sensed thighs
    pelvis_from = [i for i in _PELVIS if ok[i]] or [i for i in _THIGHS if ok[i]]
    twist_ok = chest_ok and bool(pelvis_from)
    if not pelvis_from:  # nothing sensed: use what the pose has, marked stale
        pelvis_from = _PELVIS
    pelvis_heading = _mean_heading_deg(quat, pelvis_from)
    twist = wrap_deg(chest_heading - pelvis_heading)
    rate_z = np.asarray(pose.segment_rate_rad_s, dtype=np.float64).item(_CHEST, 2)
    values[_LEAN_ROLL], fresh[_LEAN_ROLL] = roll - n.lean_roll_deg, chest_ok
    values[_LEAN_PITCH], fresh[_LEAN_PITCH] = pitch - n.lean_pitch_deg, chest_ok
    values[_TWIST], fresh[_TWIST] = wrap_deg(twist - n.twist_deg), twist_ok
    values[_TURN_RATE], fresh[_TURN_RATE] = math.degrees(rate_z), chest_ok

    # head ----------------------------------------------------------------------------------
    head_ok = ok[_HEAD] and chest_ok
    yaw, hpitch, hroll = zyx_deg(conj_mul(quat[_CHEST], quat[_HEAD]))  # the head seen from the chest
    values[_HEAD_YAW], fresh[_HEAD_YAW] = wrap_deg(yaw - n.head_yaw_deg), head_ok
    values[_HEAD_PITCH], fresh[_HEAD_PITCH] = hpitch - n.head_pitch_deg, head_ok
    values[_HEAD_ROLL], fresh[_HEAD_ROLL] = wrap_deg(hroll - n.head_roll_deg), head_ok

    # hands ---------------------------------------------------------------------------------
    t_s = pose.t_s
    dt = None if state.t_s is None else t_s - state.t_s
    head_z = joint[_J_HEAD][2]
    chest_x, chest_y, _ = joint[_J_CHEST]
    hands: list[HandState] = []
    for s, prev in ((_LEFT, state.left), (_RIGHT, state.right)):
        arm_ok = chest_ok and ok[s.clavicle] and ok[s.upper_arm] and ok[s.forearm]
        wrist, shoulder, elbow = joint[s.wrist], joint[s.shoulder], joint[s.elbow]
        above_head = wrist[2] - head_z
        above_ok = arm_ok and ok[_HEAD]
        raised = above_head >= (p.raised_release_m if prev.raised else p.raised_above_head_m)
        height = wrist[2] - shoulder[2]
        reach = (wrist[0] - shoulder[0]) * cos_h + (wrist[1] - shoulder[1]) * sin_h  # along forward, m
        lateral = (wrist[0] - chest_x) * sin_h - (wrist[1] - chest_y) * cos_h  # from the chest, along right, m
        hand, count_left, count_right = _swipe(prev, lateral, height, reach, arm_ok, t_s, dt, p,
                                               raised if above_ok else prev.raised)
        hands.append(hand)
        upper_arm = (elbow[0] - shoulder[0], elbow[1] - shoulder[1], elbow[2] - shoulder[2])
        elevation = math.degrees(vector_angle_rad(upper_arm, _DOWN))
        slots = s.hand
        values[slots.height_above_head_m], fresh[slots.height_above_head_m] = above_head, above_ok
        values[slots.height_above_shoulder_m], fresh[slots.height_above_shoulder_m] = height, arm_ok
        values[slots.raised], fresh[slots.raised] = raised, above_ok
        values[slots.elevation_deg], fresh[slots.elevation_deg] = elevation, arm_ok
        values[slots.forward_reach_m], fresh[slots.forward_reach_m] = reach, arm_ok
        values[slots.swipe_velocity_m_s], fresh[slots.swipe_velocity_m_s] = hand.velocity_m_s, arm_ok
        values[slots.swipe_left], fresh[slots.swipe_left] = count_left, arm_ok
        values[slots.swipe_right], fresh[slots.swipe_right] = count_right, arm_ok
    both_arms = (chest_ok and ok[_LEFT.upper_arm] and ok[_LEFT.forearm]
                 and ok[_RIGHT.upper_arm] and ok[_RIGHT.forearm])
    distance = norm(sub(joint[_LEFT.wrist], joint[_RIGHT.wrist]))
    values[_HANDS_DISTANCE], fresh[_HANDS_DISTANCE] = distance, both_arms

    # legs and gait -------------------------------------------------------------------------
    gait = pose.gait
    legs_ok = ok[_LEFT.thigh] and ok[_LEFT.shin] and ok[_RIGHT.thigh] and ok[_RIGHT.shin]
    if gait is None:  # every gait feature stale: no step, no stance, not walking
        for s in (_LEFT, _RIGHT):
            values[s.step] = 0
            values[s.stance] = False
        values[_WALKING] = False
        values[_CADENCE] = 0.0
        gait_ok = False
    else:
        # Steps from foot or trunk sensors (`GaitState.source`) are as good as those sensors' data.
        by_sensors = gait.source != "legs"
        for s, leg in ((_LEFT, gait.left), (_RIGHT, gait.right)):
            leg_ok = gait.sensors_fresh if by_sensors else ok[s.thigh] and ok[s.shin]
            values[s.step], fresh[s.step] = len(leg.heel_strikes_s), leg_ok
            values[s.stance], fresh[s.stance] = leg.phase == "stance", leg_ok
        gait_ok = gait.sensors_fresh if by_sensors else legs_ok
        values[_WALKING], fresh[_WALKING] = bool(gait.walking), gait_ok
        cadence = float(gait.cadence_steps_min)
        values[_CADENCE], fresh[_CADENCE] = cadence if math.isfinite(cadence) else 0.0, gait_ok
    crouch = min(_bend_deg(joint[_LEFT.hip], joint[_LEFT.knee], joint[_LEFT.ankle]),
                 _bend_deg(joint[_RIGHT.hip], joint[_RIGHT.knee], joint[_RIGHT.ankle]))
    values[_CROUCH], fresh[_CROUCH] = crouch, legs_ok
    airborne = gait is not None and gait.left.phase == "swing" and gait.right.phase == "swing"
    values[_AIRBORNE], fresh[_AIRBORNE] = airborne, gait_ok

    absolute = NeutralPosture(roll, pitch, twist, yaw, hpitch, hroll)
    return FeatureFrame(CATALOGUE, values, fresh), FeatureState(t_s, n, absolute, hands[0], hands[1])


def _swipe(prev: HandState, lateral_m: float, height_m: float, reach_m: float, ok: bool, t_s: float,
           dt: float | None, p: FeatureParams, raised: bool) -> tuple[HandState, int, int]:
    """One tick of a hand's swipe tracking: the new state (holding `raised`, the raised hysteresis to
    carry on) and the (left, right) event counts."""
    if not ok or prev.lateral_m is None or dt is None or not 0.0 < dt <= p.max_gap_s:
        return HandState(lateral_m=lateral_m if ok else None, height_m=height_m, last_swipe_dir=prev.last_swipe_dir,
                         last_swipe_t_s=prev.last_swipe_t_s, raised=raised), 0, 0
    raw = (lateral_m - prev.lateral_m) / dt
    velocity = prev.velocity_m_s + dt / (p.swipe_smoothing_s + dt) * (raw - prev.velocity_m_s)
    speed = abs(velocity)
    direction = 1 if velocity > 0 else -1
    stroke_dir, start, start_z, peak = prev.stroke_dir, prev.stroke_start_m, prev.stroke_start_z_m, prev.stroke_peak_m_s
    fired, is_return = prev.stroke_fired, prev.stroke_is_return
    if stroke_dir != 0 and (speed < 0.5 * p.swipe_start_speed_m_s or direction != stroke_dir):
        stroke_dir = 0  # the stroke ended (slowed down or reversed)
    if stroke_dir == 0 and speed >= p.swipe_start_speed_m_s:
        stroke_dir, start, start_z, peak, fired = direction, prev.lateral_m, prev.height_m, 0.0, False
        is_return = (prev.last_swipe_dir == -direction and t_s - prev.last_swipe_t_s <= p.swipe_return_s)
    last_dir, last_t = prev.last_swipe_dir, prev.last_swipe_t_s
    left = right = 0
    if stroke_dir != 0:
        peak = speed if speed > peak else peak  # max(peak, speed)
        travel = (lateral_m - start) * stroke_dir
        level = abs(height_m - start_z) <= p.swipe_max_rise_ratio * travel
        in_front = reach_m >= p.swipe_min_reach_m
        if (not fired and travel >= p.swipe_min_travel_m and peak >= p.swipe_min_peak_speed_m_s and level
                and in_front):
            fired = True
            if not is_return:
                last_dir, last_t = stroke_dir, t_s
                if stroke_dir > 0:
                    right = 1
                else:
                    left = 1
    return HandState(lateral_m, velocity, stroke_dir, start, start_z, height_m, peak, fired, is_return,
                     last_dir, last_t, raised), left, right
