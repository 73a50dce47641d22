"""One neutral posture, however the player recenters.

The simulator's fps demo leans the player 20 deg to the left from 11 s after its calibration routine,
then stands them upright again. A profile steers the mouse by the lean. Recentering while leaning (a
profile hotkey, the same route a recenter rule takes) zeroes the lean; standing upright then reads
+20 deg; recentering again with the run's ``r`` key zeroes it again, whatever came before: both
requests go through the pipeline to the features stage, the one owner of the neutral posture.
"""

from __future__ import annotations

from bodypad.outputs import OutputStage, create_backend
from bodypad.pipeline import Pipeline
from bodypad.pipeline.sensors import SensorTable
from bodypad.pipeline.values import HOTKEY, RECENTER, FeatureTick, Request, Tick, TickValues
from bodypad.rules import RulesStage, profile_from_text
from bodypad.sim.scenario import read_scenario
from bodypad.stages.features import FeaturesStage
from bodypad.stages.truth import TruthPoseStage
from bodypad.transports import open_source

PROFILE = """bodypad_profile: 1
hotkeys:
  f8: {recenter: true}
rules:
  - name: steer
    analog: {feature: torso.lean_roll_deg, gain: 1}
    do: {mouse: x}
"""


class Script:
    """An observer playing the player's hands: at each source time, read the steer rule's input, then
    make a request (None: only read); stops the run after the last step."""

    name = "script"

    def __init__(self, pipeline: Pipeline, rules: RulesStage, steps: list[tuple[float, Request | None]]) -> None:
        self.pipeline, self.rules, self.steps = pipeline, rules, list(steps)
        self.read: list[float] = []

    def observe(self, values: TickValues) -> None:
        tick = values.last(FeatureTick)
        if tick is None or not self.steps or tick.t_s < self.steps[0][0]:
            return
        _, request = self.steps.pop(0)
        self.read.append(round(self.rules.engine.handlers[0].input, 1))
        if request is not None:
            self.pipeline.request(request)
        if not self.steps:
            self.pipeline.stop("script done")


def test_a_profile_recenter_then_the_console_r_leave_an_upright_player_at_zero():
    pre = read_scenario("calibration").scripted_s  # fps-demo leans 20 deg left from pre + 11 s
    source = open_source("sim://fps-demo?speed=max")
    rules = RulesStage(profile_from_text(PROFILE, "steer.yaml"))
    backend = create_backend("record")
    pipeline = Pipeline(source, [TruthPoseStage(source.simulation), FeaturesStage(), rules,
                                 OutputStage(backend, stall_release_s=None)])
    script = Script(pipeline, rules, [
        (pre + 12.5, Request(HOTKEY, "f8")),   # leaning left: the profile's recenter
        (pre + 12.6, None),                    # still leaning, now neutral
        (pre + 14.8, Request(RECENTER)),       # upright again: the console's r
        (pre + 14.9, None),
    ])
    pipeline.add_observer(script)
    summary = pipeline.run()
    assert summary.reason == "script done"
    leaning, after_profile, upright, after_console = script.read
    assert leaning < -15 and after_profile == 0.0
    assert upright > 15 and after_console == 0.0  # one neutral: the two recenters do not add up


def test_the_request_a_profile_recenter_makes_reaches_the_neutral_only_once():
    # The two recenters stage by stage: the rules stage's recenter becomes one request,
    # and the features stage, handed it as the pipeline hands it, owns the only neutral.
    pre = read_scenario("calibration").scripted_s
    source = open_source("sim://fps-demo?speed=max")
    source.open()
    truth, features = TruthPoseStage(source.simulation), FeaturesStage()
    rules = RulesStage(profile_from_text(PROFILE, "steer.yaml"))
    steer, k = rules.engine.handlers[0], 0
    sensors = SensorTable()  # no sensor seen, so none is stale: every segment fresh

    def play_to(t_end: float) -> float:
        nonlocal k
        while k / 200 < t_end:
            rules.process(features.process(truth.process(Tick(k / 200, (), sensors))))
            for request in rules.take_requests():
                features.handle_request(request)
            k += 1
        return round(steer.input, 1)

    try:
        assert play_to(pre + 12.5) < -15
        rules.handle_request(Request(HOTKEY, "f8"))  # the profile's recenter hotkey
        assert play_to(pre + 12.6) == 0.0
        assert play_to(pre + 14.8) > 15
        features.handle_request(Request(RECENTER))  # the console's r
        assert play_to(pre + 14.9) == 0.0
        assert rules.engine.recenters == 1
    finally:
        source.close()
