"""The skeleton stage: per-sensor orientations in, the posed, walking body out (`bodypad.core.pose.Pose`).

Each tick (`Orientations` from the fusion stage):

1. calibration, when asked (`calibrate()`): the N-pose stillness check and heading motion of
   `bodypad.core.calibration.CalibrationProcedure`; or a loaded `Calibration`;
2. sensed segments ``q_seg = G ⊗ W⁻¹ ⊗ q_s ⊗ M⁻¹`` (G: the yaw recenter), the pelvis orientation
   (body configuration ``pelvis``) and every unsensed segment (``unsensed``);
3. range of motion (`bodypad.core.rom`, paper §III-D): clamped for display and flagged; a run of
   implausible frames on one segment is reported as a likely mounting or calibration problem;
4. gait (`bodypad.core.gait`, paper Algorithm 3): heel strikes from foot sensors when both feet carry
   one, else from the leg segments (ankle heights), else from a lower-back or chest sensor
   (`bodypad.core.steps`);
5. the root (`bodypad.core.locomotion`): inverse kinematics up the support leg from its planted
   ankle (paper eq. 9), then forward kinematics from the pelvis (eq. 6-8);
6. jumps (`bodypad.core.jump`, `bodypad.core.locomotion`): while the trunk sensor (lower back, else
   chest) is in free fall the body is airborne: the root follows the ballistic rise from the take-off,
   and both legs are reported in swing (the features' ``body.airborne``).

`recenter()` turns the whole body about the vertical so that the pelvis faces +x (and puts it back
over the origin) at the next tick, without a full calibration. A profile's ``recenter`` action
reaches it as the pipeline request ``"recenter"`` (`handle_request`; `bodypad.pipeline`).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np

from bodypad.core.calibration import Calibration, CalibrationParams, CalibrationProcedure, mount_problem
from bodypad.core.gait import GaitDetector, GaitParams
from bodypad.core.jump import JumpParams
from bodypad.core.kinematics import leg_chain, relative_joints
from bodypad.core.locomotion import Locomotion
from bodypad.core.pose import GaitState, LegGait, Pose
from bodypad.core.rom import apply_rom, compile_limits, frame_in_range
from bodypad.core.scalar import angular_velocities, heading_rad, mul, rotate, yaw_quat
from bodypad.core.skeleton import JOINTS, SEGMENT_INDEX, SEGMENT_NAMES
from bodypad.core.steps import StepSource
from bodypad.files.body_config import DEFAULT_BODY, BodyConfig
from bodypad.pipeline.values import RECENTER, Orientations, Request

#: A segment out of its range of motion this long (s) in a row is reported.
IMPLAUSIBLE_RUN_S = 1.0
_N = len(SEGMENT_NAMES)
_IDENTITY = (1.0, 0.0, 0.0, 0.0)
#: Per leg, the rows of its shin, thigh and pelvis segments (ankle to pelvis joint).
_LEG_ROWS = {side: tuple(SEGMENT_INDEX[n] for n in leg_chain(side)) for side in ("left", "right")}
_CHEST = SEGMENT_INDEX["chest"]
_N_JOINTS = len(JOINTS)

# The per-tick path works on plain floats, quaternions as 4-sequences (w, x, y, z) (`bodypad.core.scalar`):
# on 14 segments that is several times faster than numpy calls, each with its fixed overhead.


def _rates(quats: list[Any], prev: list[Any], dt: float, order: tuple[tuple[int, int], ...]) -> np.ndarray:
    """(14, 3) angular velocities, rad/s, from `prev` to `quats` over `dt`
    (`bodypad.core.scalar.angular_velocities` in `order`)."""
    flat: list[float] = []
    for r in angular_velocities(quats, prev, dt, order):
        flat += r
    return np.array(flat).reshape(_N, 3)


class _CalibrationCache:
    """What the stage derives from the calibration in use and the recenter yaw alone, built as it is first
    needed and kept while both stay the same. The key: ``(calibration_id, recenter_yaw_rad)``, where
    `calibration_id` counts the calibrations loaded (0: uncalibrated)."""

    __slots__ = ("calibration_id", "recenter_yaw_rad", "g", "sensors", "at_rest", "posed", "rest_rate", "rested")

    def __init__(self, calibration_id: int, recenter_yaw_rad: float) -> None:
        self.calibration_id = calibration_id
        self.recenter_yaw_rad = recenter_yaw_rad
        #: G, the recenter turn about world z, (w, x, y, z).
        self.g = yaw_quat(recenter_yaw_rad)
        #: Calibrated: the sensors the calibration covers (`SkeletonStage._calibrated_sensors`).
        self.sensors: tuple[list[int], list[str], list[int], np.ndarray, frozenset[int], frozenset[str]] | None = None
        #: Uncalibrated: the segments, their fresh flags and the pelvis, every segment at rest.
        self.at_rest: tuple[list[Any], list[bool], Any] | None = None
        #: Uncalibrated and in range: `at_rest` posed, (shown quats, shown (14, 4), offsets, joints from the root).
        self.posed: tuple[list[Any], np.ndarray, list[Any], list[Any]] | None = None
        #: (14, 3) rates, rad/s, from `at_rest` to itself: identities and turns about z, whose rotation
        #: from one tick to the next has exact zeros for its vector part, so the same for any time step.
        self.rest_rate: np.ndarray | None = None
        #: Whether the last tick showed `at_rest`'s segments.
        self.rested = False

    def holds(self, calibration_id: int, recenter_yaw_rad: float) -> bool:
        """Whether this is the cache of that key."""
        return self.calibration_id == calibration_id and self.recenter_yaw_rad == recenter_yaw_rad


class SkeletonStage:
    """Pipeline stage ``skeleton``: `Orientations` in, `Pose` out (None before any sensor is seen).

    `body` the body configuration; `calibration` a loaded result (or None: uncalibrated until
    `calibrate()` finishes); `stale_after_s` how old a sensor's last update may be for its segment to
    count as fresh; `rom_clamp` False to flag without clamping.
    """

    name = "skeleton"

    def __init__(self, body: BodyConfig = DEFAULT_BODY, calibration: Calibration | None = None, *,
                 gait_params: GaitParams | None = None, calibration_params: CalibrationParams | None = None,
                 stale_after_s: float = 0.25, rom_clamp: bool = True, jump_params: JumpParams | None = None) -> None:
        self.body = body
        self.skeleton = body.skeleton()
        self.rest = self.skeleton.rest_vectors_m
        self._rest = [tuple(v) for v in self.rest.tolist()]
        self.stale_after_s = stale_after_s
        self.rom_clamp = rom_clamp
        self.calibration_params = calibration_params
        self.gait = GaitDetector(gait_params)
        self._rom_table = compile_limits(body.rom)
        self._no_flags = dict.fromkeys(self._rom_table.names, np.False_)
        # unsensed segments in follow order: (row, row followed | -1 pelvis | -2 rest)
        self._follow = [(SEGMENT_INDEX[name], -1 if f == "pelvis" else -2 if f == "rest" else SEGMENT_INDEX[f])
                        for name, f in body.follow_order()]
        # rates: the sensed rows, then the unsensed ones in follow order, each after the row it may equal
        followers = {i for i, _ in self._follow}
        order = [(i, -1) for i in range(_N) if i not in followers]
        first: dict[int, int] = {}  # the first row following the pelvis (-1) or the rest pose (-2)
        for i, f in self._follow:
            order.append((i, f if f >= 0 else first.get(f, -1)))
            first.setdefault(f, i)
        self._rate_order = tuple(order)
        #: Root placement and jump flight; `jump` its flight detector.
        self.locomotion = Locomotion(self.skeleton.pelvis_height_m, self.skeleton.lengths_m["ankle_height_m"],
                                     jump_params)
        self.jump = self.locomotion.jump
        sites = {b.segment: b.sensor_id for b in body.sensors}
        self._trunk_sensor = sites.get("pelvis", sites.get("chest"))
        self.steps = StepSource.for_sites(body.segment_by_sensor)
        self._legs_sensed = self.steps is not None or any(b.segment.endswith(("thigh", "shin")) for b in body.sensors)
        self._procedure: CalibrationProcedure | None = None
        self._cal: Calibration | None = None
        self._calibration_id = 0  # calibrations loaded, the first part of `_CalibrationCache`'s key
        self._cal_state = "uncalibrated"
        self._cal_message = "not calibrated: run `bodypad calibrate` or stand in the N-pose and calibrate"
        self._recenter_yaw = 0.0
        self._recenter_pending = False
        self._cache = _CalibrationCache(0, self._recenter_yaw)
        self._last_seen: dict[int, float] = {}
        self._prev: tuple[float, np.ndarray] | None = None
        self._prev_quats: list[Any] = []
        self._flag_since: dict[str, float] = {}
        self.rom_warnings: dict[str, str] = {}
        self.mount_warnings: dict[int, str] = {}
        self.frames = 0
        self.rom_frames = 0
        self._reset_root()
        if calibration is not None:
            self.load_calibration(calibration)

    # --- control -------------------------------------------------------------------------------

    def calibrate(self, params: CalibrationParams | None = None) -> None:
        """Start the calibration procedure at the next tick (countdown, N-pose, heading motion)."""
        self._procedure = CalibrationProcedure(self.body.segment_by_sensor, params or self.calibration_params)
        self._cal_state = self._procedure.state
        self._cal_message = self._procedure.message

    def load_calibration(self, cal: Calibration) -> None:
        """Use a calibration result (from `bodypad.files.calibration.load_calibration`)."""
        self._cal = cal
        self._calibration_id += 1
        self._recenter_yaw = cal.recenter_yaw_rad
        self._cal_state = "calibrated"
        unresolved = [s.segment.replace("_", " ") for s in cal.sensors.values() if not s.heading_resolved]
        self._cal_message = "calibrated" + (f" (heading guessed for {', '.join(unresolved)})" if unresolved else "")
        self.mount_warnings = {}
        mounts = self.body.mounts
        for sid, s in cal.sensors.items():
            if sid in mounts:
                problem = mount_problem(s.segment, s.mount_quat)
                if problem:
                    self.mount_warnings[sid] = problem
        self.gait.reset()
        self._reset_root()

    @property
    def calibration(self) -> Calibration | None:
        """The calibration in use, with the current recenter yaw (None when uncalibrated)."""
        if self._cal is None:
            return None
        return Calibration(self._cal.sensors, self._recenter_yaw, self._cal.t_s)

    @property
    def calibration_state(self) -> str:
        """"uncalibrated", a procedure state ("countdown", "hold_still", "move"), "calibrated" or "failed"."""
        return self._cal_state

    @property
    def calibration_message(self) -> str:
        return self._cal_message

    def recenter(self) -> None:
        """At the next tick, turn the body about the vertical to face +x and move it over the origin."""
        self._recenter_pending = True

    def handle_request(self, request: Request) -> None:
        """``recenter`` through the pipeline (a profile's recenter action, the console's ``r``)."""
        if request.name == RECENTER:
            self.recenter()

    def _reset_root(self) -> None:
        """Stand over the origin, on the ground, with no earlier tick to take rates from."""
        self.locomotion.reset()
        self._prev = None

    # --- per tick ------------------------------------------------------------------------------

    def process(self, value: Orientations) -> Pose | None:
        t = float(value.t_s)
        quats: dict[int, np.ndarray] = value.quat
        if not quats:
            return None
        last_seen = self._last_seen
        for sid in value.updated:
            last_seen[sid] = t
        if self._procedure is not None:
            self._run_procedure(t, quats)
        cache = self._current_cache()
        seg, fresh, pelvis_q = self._segments(t, quats, cache)
        resting = self._cal is None  # `seg` is `cache.at_rest`'s, the same lists at every tick
        if self._recenter_pending:
            self._recenter_pending = False
            heading = heading_rad(pelvis_q)
            self._recenter_yaw -= heading
            g = yaw_quat(-heading)
            seg = [mul(g, q) for q in seg]
            pelvis_q = mul(g, pelvis_q)
            self._reset_root()
            resting = False
        if resting and cache.posed is not None:  # at rest and in range: the same as at the last tick
            shown_quats, shown, offsets, body = cache.posed
            shown, flagged, joint_flagged, any_flagged = shown.copy(), np.zeros(_N, dtype=bool), self._no_flags, False
        else:
            shown_quats, shown, flagged, joint_flagged, any_flagged = self._rom(seg, pelvis_q)
            # rotated segment vectors Q_S ⊗ V_S ⊗ Q_S⁻¹ (eq. 6), then every joint relative to the pelvis joint (eq. 8)
            offsets = list(map(rotate, shown_quats, self._rest))
            body = relative_joints(offsets)
            resting = resting and not any_flagged  # shown as they are
            if resting:  # a copy: `shown` goes out in this tick's pose
                cache.posed = (shown_quats, shown.copy(), offsets, body)
        self._watch_rom(t, joint_flagged, any_flagged)
        gait = None
        if self.steps is not None:
            phase, strikes = self.steps.update(t, value, self._cal)
            g0 = self.gait.update_detected(t, phase, strikes)
            stale = self.stale_after_s
            gait = GaitState(g0.left, g0.right, g0.support, g0.walking, g0.cadence_steps_min, self.steps.kind,
                             all(t - last_seen.get(sid, -math.inf) <= stale for sid in self.steps.sensor_ids.values()))
        elif self._legs_sensed:
            gait = self.gait.update(t, self._ankle_heights(offsets))
        support, support_down = ("left", True) if gait is None else (gait.support,
                                                                     getattr(gait, gait.support).phase == "stance")
        root, airborne = self.locomotion.update(t, body, support, support_down, self._trunk_force(value))
        if airborne and gait is not None:  # both feet off the ground
            gait = GaitState(LegGait("swing", gait.left.heel_strikes_s),
                             LegGait("swing", gait.right.heel_strikes_s), gait.support, gait.walking,
                             gait.cadence_steps_min, gait.source, gait.sensors_fresh)
        rx, ry, rz = root
        flat: list[float] = []
        for bx, by, bz in body:
            flat += (rx + bx, ry + by, rz + bz)
        joints = np.array(flat).reshape(_N_JOINTS, 3)
        prev = self._prev
        if prev is None or not t > prev[0]:
            rate = np.zeros((_N, 3))
        elif resting and cache.rested:  # still at rest
            if cache.rest_rate is None:
                cache.rest_rate = _rates(shown_quats, shown_quats, 1.0, self._rate_order)
            rate = cache.rest_rate.copy()
        else:
            rate = _rates(shown_quats, self._prev_quats, t - prev[0], self._rate_order)
        cache.rested = resting
        self._prev = (t, shown)
        self._prev_quats = shown_quats
        self.frames += 1
        if any_flagged:
            self.rom_frames += 1
        return Pose(t, joints, shown, np.array(fresh, dtype=bool), rate, gait, flagged, self._cal is not None)

    def _rom(self, seg: list[Any], pelvis_q: Any) -> tuple[list[Any], np.ndarray, np.ndarray, dict[str, Any], bool]:
        """Range of motion of one tick: the segments shown (floats and array), flags per segment and per
        joint, and whether any is flagged."""
        if frame_in_range([*seg, pelvis_q], self._rom_table):  # the usual tick: `apply_rom` would pass it through
            flat: list[float] = []
            for q in seg:
                flat += q
            shown = np.array(flat).reshape(_N, 4)
            return seg, shown, np.zeros(_N, dtype=bool), self._no_flags, False
        rom = apply_rom(np.array(seg, dtype=np.float64), self._rom_table, np.array(pelvis_q, dtype=np.float64),
                        clamp=self.rom_clamp)
        flagged = rom.segment_flagged
        return rom.segment_quat.tolist(), rom.segment_quat, flagged, rom.joint_flagged, bool(flagged.any())

    def _run_procedure(self, t: float, quats: dict[int, np.ndarray]) -> None:
        proc = self._procedure
        assert proc is not None
        state = proc.feed(t, quats)
        self._cal_state = state
        self._cal_message = proc.message
        if state == "done" and proc.result is not None:
            message = proc.message
            self._procedure = None
            self.load_calibration(proc.result)
            self._cal_message = message
        elif state == "failed":
            self._procedure = None

    def _current_cache(self) -> _CalibrationCache:
        """The cache of the calibration in use and the recenter yaw, new when either has changed."""
        cache = self._cache
        if not cache.holds(self._calibration_id, self._recenter_yaw):
            cache = self._cache = _CalibrationCache(self._calibration_id, self._recenter_yaw)
        return cache

    def _calibrated_sensors(self, cache: _CalibrationCache) -> tuple[list[int], list[str], list[int], np.ndarray,
                                                            frozenset[int], frozenset[str]]:
        """The sensors the calibration covers, in body order: ids, sites, segment rows (-1: the pelvis
        sensor of ``pelvis: sensor``), (k, 4, 4) matrices ``A`` with ``A @ q_s = G ⊗ W⁻¹ ⊗ q_s ⊗ M⁻¹``,
        and the ids and the sites as sets; built once per `cache`."""
        cal = self._cal
        assert cal is not None
        if cache.sensors is None:
            ids, sites, rows = [], [], []
            for b in self.body.sensors:
                if b.sensor_id not in cal.sensors:
                    continue
                if b.segment in SEGMENT_INDEX:
                    rows.append(SEGMENT_INDEX[b.segment])
                elif b.segment == "pelvis" and self.body.pelvis == "sensor":  # a site off the skeleton
                    rows.append(-1)
                else:  # feet, or a lower-back sensor that does not orient the pelvis
                    continue
                ids.append(b.sensor_id)
                sites.append(b.segment)
            mats = np.array([cal.sensors[i].segment_matrix(cache.recenter_yaw_rad) for i in ids]).reshape(-1, 4, 4)
            cache.sensors = (ids, sites, rows, mats, frozenset(ids), frozenset(sites))
        return cache.sensors

    def _segments(self, t: float, quats: dict[int, np.ndarray],
                  cache: _CalibrationCache) -> tuple[list[Any], list[bool], Any]:
        """The 14 segment orientations, which of them a fresh sensor drove, and the pelvis orientation.

        Uncalibrated, every segment is at rest: the same lists (`cache.at_rest`) at every tick."""
        g = cache.g
        if self._cal is None:
            if cache.at_rest is None:
                cache.at_rest = self._complete([_IDENTITY] * _N, [False] * _N, frozenset(), g, g)
            return cache.at_rest
        seg: list[Any] = [_IDENTITY] * _N
        fresh = [False] * _N
        pelvis_sensor = g
        ids, sites, rows, mats, id_set, site_set = self._calibrated_sensors(cache)
        sensed = site_set
        if not quats.keys() >= id_set:  # some calibrated sensor has no orientation yet
            have = [k for k, sid in enumerate(ids) if sid in quats]
            mats = mats[have]
            ids, rows = [ids[k] for k in have], [rows[k] for k in have]
            sensed = frozenset(sites[k] for k in have)
        if ids:
            q_seg = np.matmul(mats, np.array([quats[sid] for sid in ids])[:, :, None])[:, :, 0].tolist()
            last_seen = self._last_seen
            stale = self.stale_after_s
            never = -math.inf
            for i, sid, q in zip(rows, ids, q_seg, strict=True):
                if i < 0:
                    pelvis_sensor = q
                    continue
                seg[i] = q
                fresh[i] = t - last_seen.get(sid, never) <= stale
        return self._complete(seg, fresh, sensed, pelvis_sensor, g)

    def _complete(self, seg: list[Any], fresh: list[bool], sensed: frozenset[str], pelvis_sensor: Any,
                  g: Any) -> tuple[list[Any], list[bool], Any]:
        """Finish `_segments` once the sensed rows are in `seg`: the pelvis orientation, then (in place) the
        unsensed segments."""
        mode = self.body.pelvis
        if mode in ("chest", "chest_heading") and "chest" in sensed:
            chest = seg[_CHEST]
            pelvis = chest if mode == "chest" else yaw_quat(heading_rad(chest))
        elif mode == "sensor" and "pelvis" in sensed:
            pelvis = pelvis_sensor
        elif mode == "thighs_heading" and sensed & {"left_thigh", "right_thigh"}:
            hs = [heading_rad(seg[SEGMENT_INDEX[s]]) for s in ("left_thigh", "right_thigh") if s in sensed]
            pelvis = yaw_quat(float(np.arctan2(np.mean(np.sin(hs)), np.mean(np.cos(hs)))))
        else:
            pelvis = g
        for i, follows in self._follow:
            seg[i] = pelvis if follows == -1 else g if follows == -2 else seg[follows]
        return seg, fresh, pelvis

    def _watch_rom(self, t: float, flagged: Mapping[str, np.ndarray | np.bool_], any_flagged: bool) -> None:
        if not any_flagged and not self._flag_since:
            return
        for joint, bad in flagged.items():
            if bool(bad):
                since = self._flag_since.setdefault(joint, t)
                if t - since >= IMPLAUSIBLE_RUN_S and joint not in self.rom_warnings:
                    self.rom_warnings[joint] = (
                        f"{joint.replace('_', ' ')} has been outside its range of motion for "
                        f"{IMPLAUSIBLE_RUN_S:.0f} s: check the mounting of the sensors next to it or recalibrate")
            else:
                self._flag_since.pop(joint, None)
                self.rom_warnings.pop(joint, None)

    def _ankle_heights(self, offsets: list[tuple[float, float, float]]) -> dict[str, float]:
        """Each ankle's height relative to the pelvis joint (negative: below), metres: the vertical parts
        of the shin, thigh and pelvis segment vectors, summed in that order."""
        (ls, lt, lp), (rs, rt, rp) = _LEG_ROWS["left"], _LEG_ROWS["right"]
        return {"left": offsets[ls][2] + offsets[lt][2] + offsets[lp][2],
                "right": offsets[rs][2] + offsets[rt][2] + offsets[rp][2]}

    def _trunk_force(self, value: Orientations) -> tuple[float, float, float] | None:
        """The trunk sensor's specific force this tick, world frame (m/s², ``q ⊗ (0, f) ⊗ q*``), or None
        without a new sample."""
        sid = self._trunk_sensor
        acc = getattr(value, "acc_m_s2", None)
        if sid is not None and acc and sid in acc and sid in value.quat:
            return rotate(np.asarray(value.quat[sid], dtype=np.float64).tolist(), tuple(map(float, acc[sid])))
        return None

    # --- pipeline ------------------------------------------------------------------------------

    def close(self) -> None:
        """Nothing held: poses are values."""

    def status(self) -> dict[str, Any]:
        """Calibration state and message, mounting and ROM warnings, gait counters (JSON-able)."""
        cal = self._cal
        out: dict[str, Any] = {
            "calibration": {
                "state": self._cal_state,
                "message": self._cal_message,
                "sensors": len(cal.sensors) if cal else 0,
                "heading_unresolved": sorted(s.segment for s in cal.sensors.values() if not s.heading_resolved)
                if cal else [],
                "recenter_yaw_deg": round(float(np.degrees(self._recenter_yaw)), 1),
            },
            "mount_warnings": [self.mount_warnings[k] for k in sorted(self.mount_warnings)],
            "rom_warnings": [self.rom_warnings[k] for k in sorted(self.rom_warnings)],
            "rom_flagged_frac": round(self.rom_frames / self.frames, 4) if self.frames else 0.0,
            "frames": self.frames,
            "jumps": self.jump.jumps,
        }
        if self._legs_sensed:
            interval = self.gait.step_interval_s()
            out["gait"] = {"walking": self.gait.walking, "steps": self.gait.steps, "support": self.gait.support,
                           "cadence_steps_min": round(60.0 / interval, 1) if (interval and self.gait.walking) else 0.0}
        return out
